// Colour quantisation for GIF frames: the frame's own colours when it has at most 256 (flat-shaded
// renders often do), else a median-cut palette built from a 15-bit colour histogram with a
// nearest-colour mapping through a 32x32x32 lookup table. Renders of voxel scenes have few distinct
// colours, so no dithering is applied.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "scenes/image.h"

namespace occ {

struct GifPalette {
  std::vector<std::array<uint8_t, 3>> colors;  // 2..256 RGB entries
  // True when the frame had at most max_colors distinct colours: the palette is exactly those
  // colours and map_to_palette reproduces the frame without error.
  bool exact = false;
};

// Median cut over the frame's colours (alpha ignored). max_colors in 2..256.
GifPalette median_cut_palette(const ImageRGBA& image, int max_colors = 256);

// Maps every pixel to the index of its nearest palette entry; indices has image.width * height
// entries, row by row, written at the given stride.
void map_to_palette(const ImageRGBA& image, const GifPalette& palette, uint8_t* indices,
                    int stride);

}  // namespace occ
