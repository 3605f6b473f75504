#include "exports/png.h"

#include <isa-l/igzip_lib.h>
#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ {
namespace {

// RAII over a C FILE*.
struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// libpng reports errors through a callback that must not return; we longjmp back to the
// setjmp in the caller with the message saved here (C++ exceptions must not cross libpng).
struct PngErrorState {
  std::string message;
  int error_number =
      0;  // errno when libpng gave up: why a write failed ("Write Error" does not say)
};

void on_png_error(png_structp png, png_const_charp msg) {
  const int error_number = errno;
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  if (state) {
    state->message = msg ? msg : "unknown libpng error";
    state->error_number = error_number;
  }
  png_longjmp(png, 1);
}
void on_png_warning(png_structp, png_const_charp) {}

// The default settings (zlib level 1, no row filter) compress the image data with ISA-L's igzip
// level 1 instead of zlib: on a 1080p render it deflates 8.3 MB in ~5 ms where zlib level 1 takes
// ~28 ms and libdeflate level 1 ~19 ms, and the files come out slightly smaller (306 vs 319 kB).
// libpng still writes the signature, IHDR and the chunk framing (lengths, CRCs); only the IDAT
// payload, one zlib stream, comes from igzip.
struct IgzipBuffers {
  std::vector<uint8_t> level_buf = std::vector<uint8_t>(ISAL_DEF_LVL1_DEFAULT);
  std::vector<uint8_t> rows;                                  // filter byte + pixels, per row
  std::vector<uint8_t> idat = std::vector<uint8_t>(1 << 18);  // one IDAT chunk's payload
};

bool uses_igzip(const PngWriteOptions& o) {
  return o.compression_level == 1 && !o.filter;
}

// Rows go through igzip in batches that stay in cache; a full output buffer becomes one IDAT.
void write_idat_igzip(png_structp png, const ImageRGBA& image, int channels, IgzipBuffers& buf) {
  static const png_byte kIdat[5] = {'I', 'D', 'A', 'T', '\0'};
  const size_t W = size_t(image.width), row_bytes = W * size_t(channels) + 1;
  const int batch = int(buf.rows.size() / row_bytes);
  isal_zstream z;
  isal_deflate_init(&z);
  z.level = 1;
  z.level_buf = buf.level_buf.data();
  z.level_buf_size = uint32_t(buf.level_buf.size());
  z.gzip_flag = IGZIP_ZLIB;
  z.flush = NO_FLUSH;
  z.next_out = buf.idat.data();
  z.avail_out = uint32_t(buf.idat.size());
  for (int y0 = 0; y0 < image.height; y0 += batch) {
    const int y1 = std::min(image.height, y0 + batch);
    uint8_t* dst = buf.rows.data();
    for (int y = y0; y < y1; ++y, dst += row_bytes) {
      const uint8_t* src = image.pixels.data() + size_t(y) * W * 4;
      dst[0] = 0;  // PNG filter type None
      if (channels == 4) {
        std::memcpy(dst + 1, src, W * 4);
      } else {
        for (size_t x = 0; x < W; ++x) {
          dst[1 + 3 * x] = src[4 * x];
          dst[2 + 3 * x] = src[4 * x + 1];
          dst[3 + 3 * x] = src[4 * x + 2];
        }
      }
    }
    z.next_in = buf.rows.data();
    z.avail_in = uint32_t(dst - buf.rows.data());
    z.end_of_stream = y1 == image.height;
    for (;;) {
      if (isal_deflate(&z) != COMP_OK) png_error(png, "igzip deflate failed");
      const bool done = z.end_of_stream ? z.internal_state.state == ZSTATE_END : z.avail_in == 0;
      const size_t used = buf.idat.size() - z.avail_out;
      if (used > 0 && (z.avail_out == 0 || (done && z.end_of_stream))) {
        png_write_chunk(png, kIdat, buf.idat.data(), used);
        z.next_out = buf.idat.data();
        z.avail_out = uint32_t(buf.idat.size());
      }
      if (done) break;
    }
  }
  static const png_byte kIend[5] = {'I', 'E', 'N', 'D', '\0'};
  png_write_chunk(png, kIend, nullptr, 0);
}

}  // namespace

void write_png(const std::filesystem::path& path, const ImageRGBA& image,
               const PngWriteOptions& options) {
  const std::string where = path.string();
  if (image.empty()) throw Error(where, "cannot write an empty image as PNG");
  if (image.pixels.size() != size_t(image.width) * size_t(image.height) * 4)
    throw Error(where, "image buffer size does not match its width and height");
  if (options.compression_level < 0 || options.compression_level > 9)
    throw Error(where, "PNG compression level must be 0..9");

  AtomicFile out(path);
  {
    FilePtr file(std::fopen(out.temp_path().c_str(), "wb"));
    if (!file) throw Error(where, "cannot open temporary file for writing");

    PngErrorState state;
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, on_png_error, on_png_warning);
    if (!png) throw Error(where, "libpng could not allocate a write struct");
    png_infop info = png_create_info_struct(png);
    const int channels = options.alpha ? 4 : 3;
    // Everything is allocated before setjmp: a longjmp must not skip destructors.
    IgzipBuffers igzip_buffers;
    std::vector<uint8_t> rgb;
    std::vector<png_bytep> rows;
    if (uses_igzip(options)) {
      const size_t row_bytes = size_t(image.width) * channels + 1;
      igzip_buffers.rows.resize(row_bytes * std::max<size_t>(1, (size_t(1) << 17) / row_bytes));
    } else {
      if (!options.alpha) {
        rgb.resize(size_t(image.width) * image.height * 3);
        for (size_t n = 0; n < size_t(image.width) * image.height; ++n) {
          rgb[3 * n + 0] = image.pixels[4 * n + 0];
          rgb[3 * n + 1] = image.pixels[4 * n + 1];
          rgb[3 * n + 2] = image.pixels[4 * n + 2];
        }
      }
      const uint8_t* base = options.alpha ? image.pixels.data() : rgb.data();
      rows.resize(image.height);
      for (int y = 0; y < image.height; ++y)
        rows[y] = const_cast<png_bytep>(base + size_t(y) * image.width * channels);
    }

    if (!info || setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, info ? &info : nullptr);
      // A failed fwrite (a full disk) leaves the stream's error flag set and errno saying why.
      if (std::ferror(file.get()) && state.error_number != 0)
        throw Error(where, "PNG write failed: " + std::string(std::strerror(state.error_number)));
      throw Error(where, "PNG write failed: " + state.message);
    }
    png_init_io(png, file.get());
    png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8,
                 options.alpha ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, options.compression_level);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, options.filter ? PNG_ALL_FILTERS : PNG_FILTER_NONE);
    png_write_info(png, info);
    if (uses_igzip(options)) {
      write_idat_igzip(png, image, channels, igzip_buffers);
    } else {
      png_write_image(png, rows.data());
      png_write_end(png, nullptr);
    }
    png_destroy_write_struct(&png, &info);

    errno = 0;
    if (std::fflush(file.get()) != 0 || std::ferror(file.get()))
      throw Error(where,
                  std::string("write failed: ") + (errno ? std::strerror(errno) : "stream error"));
  }
  out.commit();
}

ImageRGBA read_png(const std::filesystem::path& path) {
  const std::string where = path.string();
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) throw Error(where, "cannot open PNG for reading (missing or unreadable)");
  uint8_t signature[8] = {};
  if (std::fread(signature, 1, 8, file.get()) != 8 || png_sig_cmp(signature, 0, 8) != 0)
    throw Error(where, "not a PNG file (bad signature)");

  PngErrorState state;
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &state, on_png_error, on_png_warning);
  if (!png) throw Error(where, "libpng could not allocate a read struct");
  png_infop info = png_create_info_struct(png);
  ImageRGBA image;
  std::vector<png_bytep> rows;
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    throw Error(where, "PNG read failed (truncated or corrupt): " + state.message);
  }
  png_init_io(png, file.get());
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info);
  const png_uint_32 height = png_get_image_height(png, info);
  const int color_type = png_get_color_type(png, info);
  const int bit_depth = png_get_bit_depth(png, info);
  if (width == 0 || height == 0 || width > 65536 || height > 65536)
    png_error(png, "image size out of range");

  // Normalise every PNG flavour to 8-bit RGBA.
  if (bit_depth == 16) png_set_strip_16(png);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_gray_to_rgb(png);
  if (!(color_type & PNG_COLOR_MASK_ALPHA) && !png_get_valid(png, info, PNG_INFO_tRNS))
    png_set_filler(png, 0xFF, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != size_t(width) * 4) png_error(png, "unsupported PNG layout");

  image.width = int(width);
  image.height = int(height);
  image.pixels.resize(size_t(width) * height * 4);
  rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = image.pixels.data() + size_t(y) * width * 4;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return image;
}

ImageCompare compare_images(const ImageRGBA& a, const ImageRGBA& b, int tolerance) {
  ImageCompare result;
  result.same_size =
      a.width == b.width && a.height == b.height && a.pixels.size() == b.pixels.size();
  if (!result.same_size) {
    result.differing_pixels =
        std::max<int64_t>(int64_t(a.width) * a.height, int64_t(b.width) * b.height);
    return result;
  }
  const size_t n = size_t(a.width) * a.height;
  uint64_t sum = 0;
  for (size_t p = 0; p < n; ++p) {
    int worst = 0;
    for (int c = 0; c < 4; ++c) {
      const int d = std::abs(int(a.pixels[4 * p + c]) - int(b.pixels[4 * p + c]));
      worst = std::max(worst, d);
      sum += uint64_t(d);
    }
    result.max_channel_difference = std::max(result.max_channel_difference, worst);
    if (worst > tolerance) ++result.differing_pixels;
  }
  result.mean_abs_difference = n ? double(sum) / double(4 * n) : 0.0;
  return result;
}

ImageRGBA difference_image(const ImageRGBA& a, const ImageRGBA& b, int tolerance) {
  if (a.width != b.width || a.height != b.height)
    throw Error("compare", "images differ in size: " + std::to_string(a.width) + "x" +
                               std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                               std::to_string(b.height));
  ImageRGBA out(a.width, a.height);
  for (size_t p = 0; p < size_t(a.width) * a.height; ++p) {
    int worst = 0;
    for (int c = 0; c < 4; ++c)
      worst = std::max(worst, std::abs(int(a.pixels[4 * p + c]) - int(b.pixels[4 * p + c])));
    uint8_t* o = out.pixels.data() + 4 * p;
    if (worst > tolerance) {
      o[0] = 255, o[1] = 0, o[2] = 0;
    } else {
      for (int c = 0; c < 3; ++c) o[c] = uint8_t(160 + a.pixels[4 * p + c] * 95 / 255);
    }
    o[3] = 255;
  }
  return out;
}

}  // namespace occ
