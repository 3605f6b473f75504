// A small seeded generator with its own integer mapping (std::uniform_int_distribution differs
// between standard libraries), so questions and captions are the same for a seed everywhere.
#pragma once

#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

namespace occ::language::internal {

class Rng {
 public:
  // One stream per (seed, key), e.g. key = the sample token: a frame's questions do not depend
  // on which other frames or splits are generated.
  Rng(uint64_t seed, std::string_view key) {
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : key) h = (h ^ c) * 1099511628211ull;
    state_ = seed * 0x9E3779B97F4A7C15ull ^ h;
  }
  // splitmix64
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  size_t below(size_t n) { return n ? size_t(next() % n) : 0; }
  bool chance(double p) { return double(next() >> 11) * 0x1.0p-53 < p; }
  template <typename T>
  void shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(i)]);
  }

 private:
  uint64_t state_;
};

}  // namespace occ::language::internal
