// PNG files for rendered images: fast writes (level 1, no row filter: libpng chunks around an
// ISA-L igzip stream, a 1080p frame in ~6 ms instead of ~100 ms at zlib's default settings),
// reads, and image comparison for golden-image tests.
#pragma once

#include <cstdint>
#include <filesystem>

#include "scenes/image.h"

namespace occ {

struct PngWriteOptions {
  // zlib 0..9. 1 without filter (the default) deflates with igzip level 1, ~20x faster than zlib
  // level 6 and ~1.3x larger; every other setting goes through libpng's zlib path.
  int compression_level = 1;
  bool filter = false;  // PNG row filters (smaller files for photos, slower)
  bool alpha = true;    // false writes RGB (drops the alpha channel)
};

// Atomic (temporary + rename); throws occ::Error naming the path on failure or an empty image.
void write_png(const std::filesystem::path& path, const ImageRGBA& image,
               const PngWriteOptions& options = {});

// Any PNG libpng reads (gray, palette, 16-bit, with or without alpha) as 8-bit RGBA.
// Throws occ::Error naming the path when it is missing, not a PNG or truncated.
ImageRGBA read_png(const std::filesystem::path& path);

struct ImageCompare {
  bool same_size = false;
  int64_t differing_pixels = 0;  // pixels where some channel differs by more than the tolerance
  int max_channel_difference = 0;
  double mean_abs_difference = 0;  // over all channels
  bool within(int64_t max_differing_pixels) const {
    return same_size && differing_pixels <= max_differing_pixels;
  }
};

// Compares channel by channel; a pixel differs when any channel differs by > tolerance.
ImageCompare compare_images(const ImageRGBA& a, const ImageRGBA& b, int tolerance = 0);

// An image that shows where a and b differ (red) over a faded a, for failed golden tests.
ImageRGBA difference_image(const ImageRGBA& a, const ImageRGBA& b, int tolerance = 0);

}  // namespace occ
