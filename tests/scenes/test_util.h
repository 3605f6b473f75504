// Small helpers shared by the scenes tests.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>

#include "scenes/atomic_file.h"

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

// Runs a python script (written to dir/name) with args; returns the exit status and output.
struct PyResult {
  int status;
  std::string output;
};
inline PyResult run_python(const std::string& python, const std::filesystem::path& dir,
                           const std::string& name, const std::string& script,
                           const std::string& args = "") {
  std::filesystem::path file = dir / name;
  write_text_atomic(file, script);
  std::filesystem::path out = dir / (name + ".out");
  std::string cmd = python + " " + file.string() + " " + args + " >" + out.string() + " 2>&1";
  int status = std::system(cmd.c_str());
  std::string output = std::filesystem::exists(out) ? read_file(out) : "";
  return {status, output};
}

inline std::filesystem::path real_sample() {
  return std::filesystem::path(OCC_SHARED_DIR) / "data" / "occ3d_sample" / "labels.npz";
}

}  // namespace occ::test
