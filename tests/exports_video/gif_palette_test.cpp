// GIF quantiser: exact for few colours, close for many, every index valid.
#include <gtest/gtest.h>

#include <cmath>

#include "exports/gif_palette.h"

using namespace occ;

TEST(GifPalette, FewColoursMapExactly) {
  ImageRGBA img(50, 40, 0x112233ff);
  for (int x = 0; x < 50; ++x) img.at(x, 10)[0] = uint8_t(100 + x);  // 50 more colours
  const GifPalette pal = median_cut_palette(img, 256);
  EXPECT_EQ(pal.colors.size(), 51u);
  std::vector<uint8_t> idx(50 * 40);
  map_to_palette(img, pal, idx.data(), 50);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 50; ++x) {
      const auto& c = pal.colors[idx[size_t(y) * 50 + x]];
      ASSERT_EQ(c[0], img.at(x, y)[0]);
      ASSERT_EQ(c[1], img.at(x, y)[1]);
      ASSERT_EQ(c[2], img.at(x, y)[2]);
    }
}

TEST(GifPalette, ManyColoursStayClose) {
  ImageRGBA img(256, 256);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(x), p[1] = uint8_t(y), p[2] = uint8_t((x + y) / 2), p[3] = 255;
    }
  const GifPalette pal = median_cut_palette(img, 256);
  EXPECT_EQ(pal.colors.size(), 256u);
  std::vector<uint8_t> idx(256 * 256);
  map_to_palette(img, pal, idx.data(), 256);
  double err = 0;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      const auto& c = pal.colors[idx[size_t(y) * 256 + x]];
      for (int k = 0; k < 3; ++k) err += std::abs(int(c[size_t(k)]) - img.at(x, y)[k]);
    }
  EXPECT_LT(err / (256.0 * 256 * 3), 6.0) << "mean error per channel";
}
