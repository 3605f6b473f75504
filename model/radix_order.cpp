#include "model/radix_order.h"

#include <array>
#include <cstring>
#include <vector>

namespace occ::model {

namespace {
constexpr int kDigitBits = 11;
constexpr uint32_t kBuckets = 1u << kDigitBits;
constexpr uint32_t kDigitMask = kBuckets - 1;
constexpr int kPasses = 3;  // 11 + 11 + 10 bits cover the 32-bit key
}  // namespace

bool descending_order(const float* keys, int64_t n, int64_t* order) {
  if (n <= 0) return true;
  // Non-negative IEEE floats order like their bit patterns; the complement turns ascending
  // radix order into descending key order while keeping ties stable.
  std::vector<uint32_t> key(static_cast<size_t>(n)), key_tmp(static_cast<size_t>(n));
  std::vector<int64_t> idx_tmp(static_cast<size_t>(n));
  std::array<std::array<uint32_t, kBuckets>, kPasses> counts{};
  uint32_t any_sign = 0;
  bool any_inf_or_nan = false;
  for (int64_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, keys + i, sizeof bits);
    any_sign |= bits;
    any_inf_or_nan |= (bits & 0x7f800000u) == 0x7f800000u;
    const uint32_t k = ~bits;
    key[size_t(i)] = k;
    order[i] = i;
    for (int p = 0; p < kPasses; ++p) ++counts[size_t(p)][(k >> (p * kDigitBits)) & kDigitMask];
  }
  // A set sign bit is a negative key or -0.0; an exponent of all ones is inf or NaN.
  if ((any_sign & 0x80000000u) != 0 || any_inf_or_nan) return false;

  uint32_t* src_key = key.data();
  uint32_t* dst_key = key_tmp.data();
  int64_t* src_idx = order;
  int64_t* dst_idx = idx_tmp.data();
  for (int p = 0; p < kPasses; ++p) {
    auto& count = counts[size_t(p)];
    const int shift = p * kDigitBits;
    // A digit every key shares (the exponent's top bits for errors in [0, 1]) moves nothing.
    if (count[(src_key[0] >> shift) & kDigitMask] == uint32_t(n)) continue;
    uint32_t offset = 0;
    for (uint32_t& c : count) {
      const uint32_t here = c;
      c = offset;
      offset += here;
    }
    for (int64_t i = 0; i < n; ++i) {
      const uint32_t k = src_key[i];
      const uint32_t at = count[(k >> shift) & kDigitMask]++;
      dst_key[at] = k;
      dst_idx[at] = src_idx[i];
    }
    std::swap(src_key, dst_key);
    std::swap(src_idx, dst_idx);
  }
  if (src_idx != order) std::memcpy(order, src_idx, size_t(n) * sizeof(int64_t));
  return true;
}

}  // namespace occ::model
