// Helpers shared by the language tests.
#pragma once

#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>

namespace occ::test {

// A fresh folder under the system temp dir, removed with everything in it at scope exit.
class LanguageTempDir {
 public:
  LanguageTempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("occ-language-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~LanguageTempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  LanguageTempDir(const LanguageTempDir&) = delete;
  LanguageTempDir& operator=(const LanguageTempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace occ::test
