// Helper of thread_environment_test: applies ensure_thread_environment() and prints what this
// process then has, and how many times it started (the re-execution must happen once).
#include <cstdio>
#include <cstdlib>
#include <string>

#include "model/thread_environment.h"

int main(int argc, char** argv) {
  if (const char* log = std::getenv("PROBE_LOG")) {
    if (FILE* f = std::fopen(log, "a")) {
      std::fputs("start\n", f);
      std::fclose(f);
    }
  }
  occ::model::ensure_thread_environment();
  auto get = [](const char* name) {
    const char* v = std::getenv(name);
    return v ? v : "-";
  };
  std::printf("%s %s", get("OMP_WAIT_POLICY"), get("OPENBLAS_THREAD_TIMEOUT"));
  for (int i = 1; i < argc; ++i) std::printf(" [%s]", argv[i]);
  std::printf("\n");
  return 0;
}
