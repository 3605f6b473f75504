// Runs `occ info` (app/cmd_info.cpp) through CLI11 as main() does and captures its stdout; shared
// by the scenes tests that link cmd_info.cpp.
#pragma once

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include "app/commands.h"

namespace occ::test {

// Returns stdout of `occ info <args>`; occ::Error propagates as in main().
inline std::string run_info(std::vector<std::string> args) {
  CLI::App app{"occ"};
  app.require_subcommand(1);
  app::add_info_command(app);
  args.insert(args.begin(), "info");
  std::reverse(args.begin(), args.end());  // CLI11 takes a reversed vector
  testing::internal::CaptureStdout();
  try {
    app.parse(args);
  } catch (...) {
    std::fflush(stdout);
    testing::internal::GetCapturedStdout();
    throw;
  }
  std::fflush(stdout);
  return testing::internal::GetCapturedStdout();
}

}  // namespace occ::test
