// R <-> B swaps between straight RGBA (ImageRGBA) and Cairo's ARGB32 (B, G, R, A bytes on
// little-endian machines) for opaque pixels, where premultiplied and straight alpha agree.
// Private to exports/.
#pragma once

#include <cstdint>
#include <cstring>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the pixel swizzles assume Cairo's ARGB32 is B,G,R,A in memory");

namespace occ {

// As 32-bit words: a loop compilers vectorise. Either direction (the swap is its own inverse).
inline void swap_red_blue(const uint8_t* src, uint8_t* dst, int count) {
  for (int n = 0; n < count; ++n) {
    uint32_t v;
    std::memcpy(&v, src + 4 * size_t(n), 4);
    v = (v & 0xFF00FF00u) | ((v >> 16) & 0xFFu) | ((v & 0xFFu) << 16);
    std::memcpy(dst + 4 * size_t(n), &v, 4);
  }
}

}  // namespace occ
