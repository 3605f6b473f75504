#include "app/progress.h"

#include <chrono>
#include <cstdio>
#include <memory>

#include <unistd.h>

namespace occ::app {

ProgressFn progress_printer(const char* verb, bool quiet) {
  if (quiet) return {};
  const bool tty = isatty(fileno(stderr));
  const auto t0 = std::chrono::steady_clock::now();
  auto last_decile = std::make_shared<size_t>(0);
  return [=](size_t done, size_t total, const std::string& label) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double eta = done ? el / done * double(total - done) : 0;
    const size_t decile = done * 10 / total;
    if (!tty && decile == *last_decile && done != total) return;
    *last_decile = decile;
    std::fprintf(stderr, "%s%s %zu/%zu (%3.0f%%) %.1f s, ~%.0f s left  %s%s", tty ? "\r\033[K" : "",
                 verb, done, total, 100.0 * double(done) / double(total), el, eta, label.c_str(),
                 tty && done != total ? "" : "\n");
  };
}

}  // namespace occ::app
