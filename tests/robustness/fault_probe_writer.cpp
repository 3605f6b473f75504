// A stand-in writer for test_fault_injection's own test: it shows that the checks there catch a
// writer that writes under the final name, and pass one that goes through scenes/atomic_file.h.
//   fault_probe_writer inplace|atomic PATH SEED [CHUNKS]
// Writes CHUNKS (default 64) x 64 kB that depend on SEED, flushed, with a pause after each (about
// 0.3 s for 4 MiB), so that a SIGKILL lands mid-write. On a failed write it exits 1 with the
// occ::Error on one line, as occ does ("occ: error: PATH: write failed: <strerror>").
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "scenes/atomic_file.h"
#include "scenes/error.h"

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::fprintf(stderr, "usage: fault_probe_writer inplace|atomic PATH SEED [CHUNKS]\n");
    return 2;
  }
  const std::string mode = argv[1];
  const std::string path = argv[2];
  std::mt19937 rng(std::stoul(argv[3]));
  const int chunks = argc == 5 ? std::stoi(argv[4]) : 64;
  std::vector<char> chunk(64 * 1024);
  try {
    std::unique_ptr<occ::AtomicFile> atomic;
    std::string target = path;
    if (mode == "atomic") {
      atomic = std::make_unique<occ::AtomicFile>(path);
      target = atomic->temp_path().string();
    } else if (mode != "inplace") {
      throw occ::Error(mode, "expected inplace or atomic");
    }
    std::FILE* f = std::fopen(target.c_str(), "wb");
    if (!f) throw occ::Error(path, std::string("cannot open for writing: ") + std::strerror(errno));
    for (int i = 0; i < chunks; ++i) {
      for (char& c : chunk) c = char(rng());
      if (std::fwrite(chunk.data(), 1, chunk.size(), f) != chunk.size() || std::fflush(f) != 0) {
        const int e = errno;
        std::fclose(f);
        throw occ::Error(path, std::string("write failed: ") + std::strerror(e));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (std::fclose(f) != 0)
      throw occ::Error(path, std::string("write failed: ") + std::strerror(errno));
    if (atomic) atomic->commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "occ: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
