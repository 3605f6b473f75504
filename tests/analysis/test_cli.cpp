// The commands as a user runs them: occ forecast then occ eval on a small world, and the error a
// user sees for a bad forecast folder. Skips when the occ binary has not been built.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "scenes/atomic_file.h"
#include "synthetic_world.h"

namespace occ {
namespace {

namespace fs = std::filesystem;

const fs::path kOcc = fs::path(OCC_BINARY_DIR) / "bin" / "occ";

struct CommandResult {
  int status;
  std::string out;
};

CommandResult run(const std::string& args) {
  const std::string cmd = kOcc.string() + " " + args + " 2>&1";
  CommandResult r{-1, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

TEST(Cli, ForecastThenEvalWritesEveryReport) {
  if (!fs::exists(kOcc)) GTEST_SKIP() << "occ not built";
  testing::TempDir dir;
  testing::SyntheticWorldOptions o;
  o.frames = 11;  // one sample: frame 4 with 6 future frames
  testing::write_synthetic_dataset(dir.path() / "data", 1, o);
  const std::string data = (dir.path() / "data").string(), fc = (dir.path() / "fc").string();
  const CommandResult f =
      run("forecast --method warp --ego-motion gt --data " + data + " --out " + fc);
  ASSERT_EQ(f.status, 0) << f.out;
  EXPECT_NE(f.out.find("wrote 1 forecasts"), std::string::npos) << f.out;
  const CommandResult e =
      run("eval --data " + data + " --forecast " + fc + " --convention occ3d -q");
  ASSERT_EQ(e.status, 0) << e.out;
  EXPECT_NE(e.out.find("Occ3D convention"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("mIoU"), std::string::npos);
  EXPECT_NE(e.out.find("L2 (m)"), std::string::npos);
  for (const char* ext : {".json", ".csv", ".md", ".tex"})
    EXPECT_TRUE(fs::exists(fs::path(fc) / (std::string("eval-occ3d") + ext))) << ext;
}

TEST(Cli, BadInputGivesOneClearErrorLine) {
  if (!fs::exists(kOcc)) GTEST_SKIP() << "occ not built";
  testing::TempDir dir;
  const CommandResult e =
      run("eval --data " + dir.path().string() + " --forecast " + (dir.path() / "none").string());
  EXPECT_EQ(e.status, 1);
  EXPECT_EQ(e.out.rfind("occ: error: ", 0), 0u) << e.out;
  const CommandResult m = run("forecast --method teleport --data x --out y");
  EXPECT_EQ(m.status, 1);
  EXPECT_NE(m.out.find("teleport"), std::string::npos) << m.out;
}

}  // namespace
}  // namespace occ
