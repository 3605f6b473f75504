// Running the occ binary as a user does, for the language command tests.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include <sys/wait.h>

namespace occ::test {

inline const std::filesystem::path& occ_binary() {
  static const std::filesystem::path p = std::filesystem::path(OCC_BINARY_DIR) / "bin" / "occ";
  return p;
}

struct CommandResult {
  int status = -1;
  std::string out;  // stdout and stderr together
};

inline CommandResult run_occ(const std::string& args) {
  const std::string cmd = occ_binary().string() + " " + args + " 2>&1";
  CommandResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace occ::test
