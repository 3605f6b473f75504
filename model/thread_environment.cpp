#include "model/thread_environment.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace occ::model {

void ensure_thread_environment() {
  const bool wait_set = std::getenv("OMP_WAIT_POLICY") != nullptr;
  const bool timeout_set = std::getenv("OPENBLAS_THREAD_TIMEOUT") != nullptr;
  if ((wait_set && timeout_set) || std::getenv("OCC_THREAD_ENVIRONMENT") != nullptr) return;
  setenv("OMP_WAIT_POLICY", "PASSIVE", /*overwrite=*/0);
  setenv("OPENBLAS_THREAD_TIMEOUT", "4", 0);  // 2^4 cycles: OpenBLAS's shortest spin
  setenv("OCC_THREAD_ENVIRONMENT", "1", 1);
  // The arguments exactly as this process got them.
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  for (size_t start = 0; start < all.size();) {
    const size_t end = all.find('\0', start);
    args.push_back(all.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  if (args.empty()) return;
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  execv("/proc/self/exe", argv.data());  // returns only on failure: carry on as we are
}

}  // namespace occ::model
