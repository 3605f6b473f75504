// Small helpers shared by the scenes tests.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>

namespace occ::test {

// A fresh folder under the system temp dir, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("occ-scenes-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Debian's python3 with numpy, or empty when absent (tests labelled "python" then skip).
inline std::string python_with_numpy() {
  const char* python = "/usr/bin/python3";
  if (!std::filesystem::exists(python)) return "";
  std::string cmd = std::string(python) + " -c 'import numpy' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0 ? python : "";
}

inline std::filesystem::path real_sample() {
  return std::filesystem::path(OCC_SHARED_DIR) / "data" / "occ3d_sample" / "labels.npz";
}

}  // namespace occ::test
