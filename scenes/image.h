// Plain image buffers shared by the renderer, the exporters and the analysis layer.
#pragma once

#include <cstdint>
#include <vector>

namespace occ {

// Row-major, top row first, 4 bytes per pixel (R, G, B, A).
struct ImageRGBA {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;

  ImageRGBA() = default;
  ImageRGBA(int w, int h, uint32_t fill_rgba = 0)
      : width(w), height(h), pixels(size_t(w) * size_t(h) * 4) {
    for (size_t n = 0; n < size_t(w) * size_t(h); ++n) {
      pixels[4 * n + 0] = uint8_t(fill_rgba >> 24);
      pixels[4 * n + 1] = uint8_t(fill_rgba >> 16);
      pixels[4 * n + 2] = uint8_t(fill_rgba >> 8);
      pixels[4 * n + 3] = uint8_t(fill_rgba);
    }
  }
  uint8_t* at(int x, int y) { return pixels.data() + (size_t(y) * width + x) * 4; }
  const uint8_t* at(int x, int y) const { return pixels.data() + (size_t(y) * width + x) * 4; }
  bool empty() const { return width == 0 || height == 0; }
};

// Single-channel buffers for tests and analysis (depth in metres, class ids, ...).
template <typename T>
struct Buffer2D {
  int width = 0, height = 0;
  std::vector<T> values;

  Buffer2D() = default;
  Buffer2D(int w, int h, T fill = T{}) : width(w), height(h), values(size_t(w) * size_t(h), fill) {}
  T& at(int x, int y) { return values[size_t(y) * width + x]; }
  const T& at(int x, int y) const { return values[size_t(y) * width + x]; }
};

}  // namespace occ
