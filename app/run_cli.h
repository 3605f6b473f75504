// Parses and runs a CLI11 app the way `occ` reports errors: usage errors through CLI11's exit,
// occ::Error and other exceptions as one "occ: error: ..." line and status 1.
#pragma once

#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "scenes/error.h"

namespace occ::app {

inline int run_cli(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "occ: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace occ::app
