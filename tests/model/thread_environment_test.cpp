// ensure_thread_environment(): sets the thread-pool variables the libraries read at load time by
// re-executing the process once with the same arguments, and keeps what the user set.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

std::string run(const std::string& env) {
  const std::string cmd = env + " " + THREAD_ENV_PROBE + " 'one arg' two 2>&1";
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    std::array<char, 256> buf{};
    while (fgets(buf.data(), int(buf.size()), p)) out += buf.data();
    pclose(p);
  }
  return out;
}

int starts(const std::filesystem::path& log) {
  std::ifstream in(log);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line == "start";
  return n;
}

TEST(ThreadEnvironment, SetsBothOnceAndKeepsTheArguments) {
  const auto log = std::filesystem::temp_directory_path() / "occ_thread_env_probe.log";
  std::filesystem::remove(log);
  EXPECT_EQ(run("env -u OMP_WAIT_POLICY -u OPENBLAS_THREAD_TIMEOUT -u OCC_THREAD_ENVIRONMENT "
                "PROBE_LOG=" +
                log.string()),
            "PASSIVE 4 [one arg] [two]\n");
  EXPECT_EQ(starts(log), 2);  // the original process and its one re-execution
  std::filesystem::remove(log);
}

TEST(ThreadEnvironment, KeepsWhatTheUserSet) {
  EXPECT_EQ(run("env -u OCC_THREAD_ENVIRONMENT OMP_WAIT_POLICY=ACTIVE OPENBLAS_THREAD_TIMEOUT=28"),
            "ACTIVE 28 [one arg] [two]\n");
  EXPECT_EQ(run("env -u OCC_THREAD_ENVIRONMENT -u OPENBLAS_THREAD_TIMEOUT OMP_WAIT_POLICY=ACTIVE"),
            "ACTIVE 4 [one arg] [two]\n");
}

}  // namespace
