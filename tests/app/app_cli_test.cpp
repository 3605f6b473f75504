// `occ` starts without libtorch (the model commands load it from a plugin when they run), and
// the model commands still work, with their help and errors, through that plugin.
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "scenes/atomic_file.h"
#include "scenes/occ3d_io.h"

namespace {
namespace fs = std::filesystem;

const fs::path kBin = fs::path(OCC_BINARY_DIR) / "bin";
const fs::path kOcc = kBin / "occ";

// Runs `command` through the shell; returns its exit status, stdout + stderr in *output.
int run(const std::string& command, std::string* output) {
  output->clear();
  std::FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class App : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kOcc)) GTEST_SKIP() << "occ not built at " << kOcc;
  }
};

TEST_F(App, OccDoesNotLinkLibtorch) {
  std::string out;
  ASSERT_EQ(run("readelf -d " + kOcc.string(), &out), 0) << out;
  EXPECT_NE(out.find("(NEEDED)"), std::string::npos) << out;
  EXPECT_EQ(out.find("libtorch"), std::string::npos) << out;
  EXPECT_EQ(out.find("libc10"), std::string::npos) << out;
  // The plugin is where libtorch is.
  ASSERT_EQ(run("readelf -d " + (kBin / "occ-model-commands.so").string(), &out), 0) << out;
  EXPECT_NE(out.find("libtorch"), std::string::npos) << out;
}

TEST_F(App, HelpListsTheModelCommandsAndTheirOptions) {
  std::string out;
  ASSERT_EQ(run(kOcc.string() + " --help", &out), 0) << out;
  for (const char* name : {"train", "tokenize", "reconstruct", "render", "video"})
    EXPECT_NE(out.find(std::string("  ") + name + " "), std::string::npos) << name << "\n" << out;
  ASSERT_EQ(run(kOcc.string() + " tokenize --help", &out), 0) << out;
  EXPECT_NE(out.find("Usage: occ tokenize"), std::string::npos) << out;
  EXPECT_NE(out.find("--weights"), std::string::npos) << out;
  ASSERT_EQ(run(kOcc.string() + " train tokenizer --help", &out), 0) << out;
  EXPECT_NE(out.find("--resume"), std::string::npos) << out;
}

TEST_F(App, ModelCommandsRunThroughThePluginWithTheirErrors) {
  const fs::path dir = fs::temp_directory_path() / ("occ_app_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path sample = fs::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
  std::string out;
  ASSERT_EQ(run(kOcc.string() + " reconstruct " + sample.string() + " -o " + (dir / "r.npz").string(), &out), 0) << out;
  EXPECT_NE(out.find("recon mIoU"), std::string::npos) << out;
  EXPECT_EQ(out.find("WARNING"), std::string::npos) << "torch's beta warning leaks: " << out;
  const occ::OccupancyGrid g = occ::read_labels_npz(dir / "r.npz");
  EXPECT_GT(g.occupied_count(), 0u);
  // A bad input: status 1 and the file named, as for every other command.
  EXPECT_EQ(run(kOcc.string() + " tokenize " + (dir / "missing.npz").string() + " -o " + (dir / "t.npy").string(), &out), 1);
  EXPECT_NE(out.find("occ: error: " + (dir / "missing.npz").string()), std::string::npos) << out;
  // Usage errors keep CLI11's status (non-zero) and message.
  EXPECT_NE(run(kOcc.string() + " train", &out), 0);
  EXPECT_NE(out.find("A subcommand is required"), std::string::npos) << out;
  // occ train thresholds: a sweep on a small held-out set writes weights that carry the best rule.
  ASSERT_EQ(run(kOcc.string() + " generate -o " + (dir / "calib").string() +
                    " -n 1 --frames 2 --seed 3 --val-ratio 1 --no-lidar-mask --no-camera-mask",
                &out),
            0)
      << out;
  ASSERT_EQ(run(kOcc.string() + " train thresholds " + (dir / "calib").string() + " -q --from -1 --to 1 --step 1 -o " +
                    (dir / "tuned.safetensors").string(),
                &out),
            0)
      << out;
  EXPECT_NE(out.find("best by miou: margin "), std::string::npos) << out;
  ASSERT_EQ(run(kOcc.string() + " reconstruct " + sample.string() + " -w " + (dir / "tuned.safetensors").string() +
                    " -o " + (dir / "r2.npz").string(),
                &out),
            0)
      << out;
  ASSERT_EQ(run(kOcc.string() + " reconstruct " + sample.string() + " --occupied-margin 10000 -o " +
                    (dir / "none.npz").string(),
                &out),
            0)
      << out;
  EXPECT_EQ(occ::read_labels_npz(dir / "none.npz").occupied_count(), 0u);
  EXPECT_NE(run(kOcc.string() + " train thresholds " + (dir / "calib").string() + " --step 0 -o " +
                    (dir / "x.safetensors").string(),
                &out),
            0);
  EXPECT_NE(out.find("--step > 0"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "x.safetensors"));
  // A missing plugin is a clear error naming it.
  EXPECT_EQ(run("OCC_MODEL_COMMANDS=" + (dir / "none.so").string() + " " + kOcc.string() + " tokenize x -o y", &out), 1);
  EXPECT_NE(out.find((dir / "none.so").string() + ": cannot load the model commands"), std::string::npos) << out;
  fs::remove_all(dir);
}

TEST_F(App, ForecastHandsModelMethodsToThePlugin) {
  const fs::path dir = fs::temp_directory_path() / ("occ_app_fc_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string data = (dir / "d").string();
  std::string out;
  ASSERT_EQ(run(kOcc.string() + " generate -o " + data + " -n 1 --frames 12 --seed 4 --val-ratio 1", &out), 0) << out;
  ASSERT_EQ(run(kOcc.string() + " forecast --method token-shift -q --data " + data + " -o " + (dir / "ts").string(), &out), 0)
      << out;
  EXPECT_NE(out.find("wrote 2 forecasts"), std::string::npos) << out;  // 12 frames: samples 4 and 5
  const std::string manifest = occ::read_file(dir / "ts" / "forecast.json");
  EXPECT_NE(manifest.find("\"token-shift\""), std::string::npos) << manifest;
  // occ eval reads it like any forecast folder.
  ASSERT_EQ(run(kOcc.string() + " eval --data " + data + " -f " + (dir / "ts").string() + " -o " + (dir / "ev").string(),
                &out),
            0)
      << out;
  // A model method's own option is rejected by a baseline, and a bad tokenizer file is named.
  EXPECT_NE(run(kOcc.string() + " forecast --method copy --tokenizer x --data " + data + " -o " + (dir / "c").string(), &out),
            0);
  EXPECT_NE(out.find("'--tokenizer' is not one of method copy's"), std::string::npos) << out;
  EXPECT_EQ(run(kOcc.string() + " forecast --method token-shift --tokenizer " + (dir / "none.safetensors").string() +
                    " --data " + data + " -o " + (dir / "t2").string(),
                &out),
            1);
  EXPECT_NE(out.find((dir / "none.safetensors").string()), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
