// PNG IO: lossless round trips, atomic writes, clear errors, image comparison.
#include <gtest/gtest.h>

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
