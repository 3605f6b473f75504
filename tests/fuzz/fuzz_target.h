// Shared by the libFuzzer targets (docs/ROBUSTNESS.md). Each target feeds its input to one parser;
// the property under test is that bad input ends in an occ::Error (scenes/error.h) and nothing
// else: another exception type escapes, and a crash, leak, sanitizer report or time-out is
// reported by libFuzzer. The same sources are built with replay_main.cpp in the normal build,
// which runs the committed seeds and regression inputs as a CTest test.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "scenes/error.h"

namespace occ::fuzz {

// Runs `parse`; an occ::Error is the expected outcome of most inputs.
template <typename F>
void expect_only_occ_errors(F&& parse) {
  try {
    parse();
  } catch (const occ::Error&) {
  }
}

// A property that must hold for every accepted input (a round trip, say): abort() makes
// libFuzzer (and the replay test) report the input.
inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz property violated: %s\n", what);
    std::abort();
  }
}

inline std::string_view as_text(const uint8_t* data, size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

}  // namespace occ::fuzz
