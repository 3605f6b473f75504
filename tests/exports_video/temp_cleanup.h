// Removes a test executable's scratch folder (under the system temp dir, named with its pid) when
// the test program ends, so runs don't pile up files in /tmp.
#pragma once

#include <filesystem>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

namespace occ::test {

class ScratchCleanup : public ::testing::Environment {
 public:
  explicit ScratchCleanup(std::string prefix) : prefix_(std::move(prefix)) {}
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(
        std::filesystem::temp_directory_path() / (prefix_ + std::to_string(::getpid())), ec);
  }

 private:
  std::string prefix_;
};

}  // namespace occ::test
