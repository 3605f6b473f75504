// PNG IO: lossless round trips, atomic writes, clear errors, image comparison.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "exports/png.h"
#include "render_test_util.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ {
namespace {

ImageRGBA gradient(int w, int h) {
  ImageRGBA img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(x * 7), p[1] = uint8_t(y * 3), p[2] = uint8_t(x ^ y), p[3] = uint8_t(255 - x);
    }
  return img;
}

TEST(Png, RoundTripIsLossless) {
  const auto path = test::output_dir() / "png_roundtrip.png";
  const ImageRGBA img = gradient(97, 45);
  write_png(path, img);
  const ImageRGBA back = read_png(path);
  ASSERT_EQ(back.width, 97);
  ASSERT_EQ(back.height, 45);
  EXPECT_EQ(back.pixels, img.pixels);
  const ImageCompare cmp = compare_images(img, back);
  EXPECT_TRUE(cmp.within(0));
  EXPECT_EQ(cmp.max_channel_difference, 0);
}

TEST(Png, RgbWriteDropsAlpha) {
  const auto path = test::output_dir() / "png_rgb.png";
  PngWriteOptions o;
  o.alpha = false;
  o.compression_level = 6;
  o.filter = true;
  write_png(path, gradient(20, 10), o);
  const ImageRGBA back = read_png(path);
  EXPECT_EQ(back.at(3, 2)[0], uint8_t(21));
  EXPECT_EQ(back.at(3, 2)[3], 255);
}

TEST(Png, WritesAreAtomicAndLeaveNoTemporaries) {
  const auto dir = test::output_dir() / "png_atomic";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "image.png";
  write_png(path, gradient(8, 8));
  // A failing write (empty image) leaves the previous file as it was.
  EXPECT_THROW(write_png(path, ImageRGBA()), Error);
  EXPECT_EQ(read_png(path).width, 8);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(Png, BadFilesGiveErrorsNamingThem) {
  const auto dir = test::output_dir();
  try {
    read_png(dir / "missing.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos);
  }
  const auto text = dir / "not_a_png.png";
  std::ofstream(text) << "hello, not a png at all";
  EXPECT_THROW(read_png(text), Error);
  // A truncated PNG: the first 100 bytes of a real one.
  const auto good = dir / "png_full.png";
  write_png(good, gradient(64, 64));
  const std::string bytes = read_file(good);
  const auto cut = dir / "png_truncated.png";
  write_file_atomic(cut, bytes.data(), 100);
  try {
    read_png(cut);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("png_truncated.png"), std::string::npos) << e.what();
  }
}

// Runs a shell command; true when it exits 0.
bool run(const std::string& command) { return std::system(command.c_str()) == 0; }

// The default write (igzip stream in libpng chunks) must be a PNG any decoder reads back to the
// same bytes: libpng, ffmpeg, and a strict decoder in Python's zlib that checks every chunk CRC,
// the zlib checksum, that the stream ends exactly with the data, and the row filters.
TEST(Png, DefaultWritesDecodeIdenticallyEverywhere) {
  const auto dir = test::output_dir();
  // A real 1080p render spans several IDAT chunks; the wide image has rows longer than one
  // compression batch; the 1x1 and RGB ones cover the small and 3-channel cases.
  const ImageRGBA chase =
      read_png(std::filesystem::path(OCC_TEST_DATA_DIR) / "render" / "golden_chase.png");
  struct Case {
    std::string name;
    ImageRGBA image;
    bool alpha;
  };
  const std::vector<Case> cases = {{"png_fast_chase.png", chase, true},
                                   {"png_fast_chase_rgb.png", chase, false},
                                   {"png_fast_wide.png", gradient(40000, 3), true},
                                   {"png_fast_1x1.png", gradient(1, 1), true}};
  const bool have_ffmpeg = run("ffmpeg -version >/dev/null 2>&1");
  const bool have_python = run("/usr/bin/python3 -c 'import zlib' >/dev/null 2>&1");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    PngWriteOptions o;
    o.alpha = c.alpha;
    const auto path = dir / c.name;
    write_png(path, c.image, o);
    ImageRGBA expected = c.image;
    if (!c.alpha)
      for (size_t p = 0; p < expected.pixels.size(); p += 4) expected.pixels[p + 3] = 255;
    EXPECT_EQ(read_png(path).pixels, expected.pixels);

    // The raw bytes other decoders should produce: RGBA or RGB, rows top first.
    std::string raw;
    for (size_t p = 0; p < expected.pixels.size(); p += 4)
      raw.append(reinterpret_cast<const char*>(&expected.pixels[p]), c.alpha ? 4 : 3);
    const auto want = dir / (c.name + ".want.raw");
    write_file_atomic(want, raw.data(), raw.size());
    if (have_ffmpeg) {
      const auto got = dir / (c.name + ".ffmpeg.raw");
      ASSERT_TRUE(run("ffmpeg -v error -y -i '" + path.string() + "' -f rawvideo -pix_fmt " +
                      (c.alpha ? "rgba" : "rgb24") + " '" + got.string() + "'"));
      EXPECT_TRUE(read_file(got) == raw) << "ffmpeg decodes different pixels";
    }
    if (have_python) {
      const std::string script = R"PY(
import struct, sys, zlib
data = open(sys.argv[1], 'rb').read()
assert data[:8] == b'\x89PNG\r\n\x1a\n', 'signature'
pos, idat, chunks = 8, b'', []
while pos < len(data):
    n, kind = struct.unpack('>I4s', data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    crc, = struct.unpack('>I', data[pos + 8 + n:pos + 12 + n])
    assert zlib.crc32(kind + body) == crc, 'CRC of ' + kind.decode()
    chunks.append(kind)
    if kind == b'IHDR': w, h, depth, ctype = struct.unpack('>IIBB', body[:10])
    if kind == b'IDAT': idat += body
    pos += 12 + n
assert chunks[0] == b'IHDR' and chunks[-1] == b'IEND' and pos == len(data), chunks
d = zlib.decompressobj()
pixels = d.decompress(idat)
assert d.eof and not d.unused_data, 'zlib stream must end exactly with the IDAT data'
stride = w * {6: 4, 2: 3}[ctype]
assert depth == 8 and len(pixels) == h * (stride + 1)
assert all(pixels[y * (stride + 1)] == 0 for y in range(h)), 'filter type'
out = b''.join(pixels[y * (stride + 1) + 1:(y + 1) * (stride + 1)] for y in range(h))
assert out == open(sys.argv[2], 'rb').read(), 'pixels differ'
)PY";
      const auto script_path = dir / "png_strict_decode.py";
      write_text_atomic(script_path, script);
      EXPECT_TRUE(run("/usr/bin/python3 '" + script_path.string() + "' '" + path.string() +
                      "' '" + want.string() + "'"));
    }
  }
}

TEST(Png, CompareCountsPixelsAboveTolerance) {
  ImageRGBA a = gradient(10, 10), b = a;
  b.at(1, 1)[0] = uint8_t(b.at(1, 1)[0] + 2);
  b.at(2, 2)[1] = uint8_t(b.at(2, 2)[1] + 9);
  EXPECT_EQ(compare_images(a, b, 0).differing_pixels, 2);
  EXPECT_EQ(compare_images(a, b, 2).differing_pixels, 1);
  EXPECT_EQ(compare_images(a, b, 9).differing_pixels, 0);
  EXPECT_EQ(compare_images(a, b, 0).max_channel_difference, 9);
  EXPECT_FALSE(compare_images(a, gradient(10, 11)).same_size);
  EXPECT_FALSE(compare_images(a, gradient(10, 11)).within(1000));
  const ImageRGBA d = difference_image(a, b, 2);
  EXPECT_EQ(d.at(2, 2)[0], 255);
  EXPECT_EQ(d.at(2, 2)[1], 0);
}

}  // namespace
}  // namespace occ
