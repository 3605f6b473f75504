// The message of the occ::Error that f() throws, or "" when it throws none; for tests that check
// an error names the file and the problem.
#pragma once

#include <string>

#include "scenes/error.h"

namespace occ::test {

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const occ::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace occ::test
