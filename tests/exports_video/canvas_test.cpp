// Canvas: text, legend, panels and titles change the pixels where expected (and only there);
// vector documents appear only when finished.
#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

#include "exports/canvas.h"
#include "scenes/error.h"
#include "temp_cleanup.h"

namespace fs = std::filesystem;
using namespace occ;

namespace {

[[maybe_unused]] ::testing::Environment* const kCleanup =
    ::testing::AddGlobalTestEnvironment(new occ::test::ScratchCleanup("occ_canvas_test_"));

constexpr uint32_t kBg = 0xf0f0f0ff;

// Pixels in r (clamped to the image) that differ from the background colour.
int64_t changed_in(const ImageRGBA& img, const Rect& r) {
  int64_t n = 0;
  for (int y = std::max(0, int(r.y)); y < std::min(img.height, int(std::ceil(r.bottom()))); ++y)
    for (int x = std::max(0, int(r.x)); x < std::min(img.width, int(std::ceil(r.right()))); ++x) {
      const uint8_t* p = img.at(x, y);
      if (p[0] != 0xf0 || p[1] != 0xf0 || p[2] != 0xf0) ++n;
    }
  return n;
}

int64_t changed_total(const ImageRGBA& img) { return changed_in(img, {0, 0, 1e9, 1e9}); }

bool has_color_near(const ImageRGBA& img, const Rect& r, Rgb c, int tol) {
  for (int y = std::max(0, int(r.y)); y < std::min(img.height, int(r.bottom())); ++y)
    for (int x = std::max(0, int(r.x)); x < std::min(img.width, int(r.right())); ++x) {
      const uint8_t* p = img.at(x, y);
      if (std::abs(p[0] - c.r) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[2] - c.b) <= tol)
        return true;
    }
  return false;
}

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("occ_canvas_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Canvas, RasterStartsAsTheBackground) {
  Canvas c = Canvas::raster(64, 32, Color::hex(kBg));
  const ImageRGBA img = c.to_image();
  ASSERT_EQ(img.width, 64);
  ASSERT_EQ(img.height, 32);
  EXPECT_EQ(changed_total(img), 0);
  EXPECT_EQ(img.at(5, 5)[3], 255);
}

TEST(Canvas, TextInksInsideItsBoxOnly) {
  Canvas c = Canvas::raster(400, 100, Color::hex(kBg));
  TextStyle ts;
  ts.size = 24;
  const Rect box = c.text("Ground truth", {20, 30}, ts);
  const ImageRGBA img = c.to_image();
  EXPECT_NEAR(box.x, 20, 1e-9);
  EXPECT_NEAR(box.y, 30, 1e-9);  // VAlign::Top: the line box starts at the anchor
  EXPECT_GT(box.w, 100);
  EXPECT_GT(box.h, 24);
  const int64_t inside = changed_in(img, {box.x - 1, box.y - 1, box.w + 2, box.h + 2});
  EXPECT_GT(inside, 200) << "text should ink a good number of pixels";
  EXPECT_EQ(changed_total(img), inside) << "no ink outside the text's box";
}

TEST(Canvas, TextAlignmentMovesTheBox) {
  Canvas c = Canvas::raster(400, 100, Color::hex(kBg));
  TextStyle ts;
  ts.size = 20;
  ts.halign = HAlign::Center;
  ts.valign = VAlign::Middle;
  const Rect centred = c.text("t = +1.5 s", {200, 50}, ts);
  EXPECT_NEAR(centred.x + centred.w / 2, 200, 0.5);
  ts.halign = HAlign::Right;
  const Rect right = c.measure_text("t = +1.5 s", ts);
  EXPECT_NEAR(right.w, centred.w, 1e-9);
  TextStyle bold = ts;
  bold.bold = true;
  EXPECT_GT(c.measure_text("t = +1.5 s", bold).w, centred.w);
  EXPECT_GT(c.measure_text("t = +1.5 s, future", ts).w, centred.w);
}

TEST(Canvas, LegendDrawsEverySwatchAndLabel) {
  Canvas c = Canvas::raster(900, 200, Color::hex(kBg));
  const std::vector<int> ids = {1, 4, 7, 11, 16};
  const auto items = class_legend_items(ids, Palette::OccWorld);
  ASSERT_EQ(items.size(), 5u);
  EXPECT_EQ(items[3].label, "driveable surface");  // pretty names
  LegendStyle style;
  style.background = Color{0, 0, 0, 0};
  const Rect measured = c.measure_legend(items, style);
  const Rect box = c.legend(items, {10, 10}, style);
  EXPECT_NEAR(box.w, measured.w, 1e-9);
  EXPECT_NEAR(box.h, measured.h, 1e-9);
  const ImageRGBA img = c.to_image();
  for (int id : ids)
    EXPECT_TRUE(has_color_near(img, box, class_color(id, Palette::OccWorld), 2))
        << "swatch of " << class_name(id) << " missing";
  EXPECT_EQ(changed_total(img), changed_in(img, box)) << "legend drew outside its box";
  // A class not listed is not drawn.
  EXPECT_FALSE(has_color_near(img, box, class_color(3, Palette::OccWorld), 2));
}

TEST(Canvas, LegendWrapsToTheMaximumWidth) {
  Canvas c = Canvas::raster(900, 400, Color::hex(kBg));
  std::vector<int> ids;
  for (int i = 0; i < kNumSemanticClasses; ++i) ids.push_back(i);
  const auto items = class_legend_items(ids, Palette::NuScenes);
  LegendStyle one_row;
  LegendStyle wrapped;
  wrapped.max_width = 400;
  const Rect a = c.measure_legend(items, one_row);
  const Rect b = c.measure_legend(items, wrapped);
  EXPECT_GT(a.w, 400);
  EXPECT_LE(b.w, 400);
  EXPECT_GT(b.h, 2 * a.h);
  LegendStyle vertical;
  vertical.vertical = true;
  const Rect v = c.measure_legend(items, vertical);
  EXPECT_GT(v.h, 17 * vertical.swatch);
}

TEST(Canvas, ClassesPresentListsOnlyDrawnClasses) {
  ClassHistogram a{}, b{};
  a[4] = 10;
  a[17] = 1000;  // free is never a legend entry
  b[11] = 3;
  b[0] = 1;
  EXPECT_EQ(classes_present({a, b}), (std::vector<int>{0, 4, 11}));
  EXPECT_TRUE(classes_present({}).empty());
}

TEST(Canvas, ImagePanelsAreCopiedExactlyAndScaled) {
  ImageRGBA panel(40, 30, 0x3366ccff);
  panel.at(0, 0)[0] = 255;  // a marker pixel
  Canvas c = Canvas::raster(200, 100, Color::hex(kBg));
  c.image(panel, {10, 20, 40, 30});
  c.image(panel, {100, 20, 80, 60}, false);  // 2x, nearest
  const ImageRGBA img = c.to_image();
  EXPECT_EQ(img.at(10, 20)[0], 255);
  EXPECT_EQ(img.at(11, 20)[0], 0x33);
  EXPECT_EQ(img.at(49, 49)[2], 0xcc);
  EXPECT_EQ(changed_in(img, {10, 20, 40, 30}), 40 * 30);
  EXPECT_EQ(changed_in(img, {100, 20, 80, 60}), 80 * 60);
  EXPECT_EQ(changed_total(img), 40 * 30 + 80 * 60);
  EXPECT_EQ(img.at(101, 21)[0], 255) << "nearest 2x keeps the marker a 2x2 block";
}

TEST(Canvas, TranslucentPanelsBlend) {
  ImageRGBA half(10, 10, 0x00000080);
  Canvas c = Canvas::raster(20, 20, Color::hex(0xffffffff));
  c.image(half, {0, 0, 10, 10});
  const ImageRGBA img = c.to_image();
  EXPECT_NEAR(img.at(5, 5)[0], 127, 2);
  EXPECT_EQ(img.at(15, 15)[0], 255);
}

TEST(Canvas, RasterFromImageRoundTrips) {
  ImageRGBA src(33, 17, 0x102030ff);
  src.at(3, 4)[1] = 200;
  Canvas c = Canvas::raster(src);
  EXPECT_EQ(c.to_image().pixels, src.pixels);
}

TEST(Canvas, PanelTitleIsCentredInItsBand) {
  Canvas c = Canvas::raster(300, 200, Color::hex(kBg));
  TextStyle ts;
  ts.size = 16;
  ts.color = Color{1, 1, 1, 1};
  c.panel_title({0, 0, 300, 200}, "Forecast", 30, ts, Color{0, 0, 0, 1});
  const ImageRGBA img = c.to_image();
  EXPECT_GT(changed_in(img, {0, 0, 300, 30}), 300 * 30 * 98 / 100);  // antialiased text may hit f0
  EXPECT_EQ(changed_in(img, {0, 30, 300, 170}), 0);
  // White text pixels sit around the centre column.
  int min_x = 300, max_x = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 300; ++x)
      if (img.at(x, y)[0] > 128) min_x = std::min(min_x, x), max_x = std::max(max_x, x);
  EXPECT_NEAR((min_x + max_x) / 2.0, 150, 3);
}

TEST(Canvas, ScaledRasterMatchesTheLayoutInPoints) {
  // 2x scale: the same drawing covers 4x the pixels.
  auto draw = [](double scale) {
    Canvas c = Canvas::raster(int(100 * scale), int(50 * scale), Color::hex(kBg), scale);
    EXPECT_NEAR(c.width(), 100, 1e-9);
    c.fill_rect({10, 10, 20, 10}, Color{1, 0, 0, 1});
    return changed_total(c.to_image());
  };
  EXPECT_EQ(draw(1), 200);
  EXPECT_EQ(draw(2), 800);
}

TEST(Canvas, VectorDocumentsAppearOnlyWhenFinished) {
  const fs::path dir = temp_dir("vector");
  for (const char* name : {"fig.pdf", "fig.svg"}) {
    const fs::path path = dir / name;
    {
      Canvas c = std::string(name).find(".pdf") != std::string::npos ? Canvas::pdf(path, 200, 100)
                                                                      : Canvas::svg(path, 200, 100);
      EXPECT_TRUE(c.is_vector());
      c.text("unfinished", {10, 10}, TextStyle{});
    }
    EXPECT_FALSE(fs::exists(path)) << name;
    {
      Canvas c = std::string(name).find(".pdf") != std::string::npos ? Canvas::pdf(path, 200, 100)
                                                                      : Canvas::svg(path, 200, 100);
      c.image(ImageRGBA(8, 8, 0xff0000ff), {10, 10, 40, 40}, false);
      c.legend(class_legend_items({4, 11}, Palette::OccWorld), {60, 10}, LegendStyle{});
      c.finish();
      EXPECT_THROW(c.text("after", {0, 0}, TextStyle{}), occ::Error);
      EXPECT_THROW(c.to_image(), occ::Error);
    }
    ASSERT_TRUE(fs::exists(path)) << name;
    std::ifstream f(path, std::ios::binary);
    const std::string head(64, '\0');
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (std::string(name).find(".pdf") != std::string::npos)
      EXPECT_EQ(bytes.substr(0, 5), "%PDF-");
    else
      EXPECT_NE(bytes.find("<svg"), std::string::npos);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()),
              std::string(name).find(".pdf") != std::string::npos ? 1 : 2);
  }
}

TEST(Canvas, UnwritableVectorPathNamesTheFile) {
  const fs::path dir = temp_dir("vector_bad");
  std::ofstream(dir / "file") << "x";
  const fs::path bad = dir / "file" / "fig.pdf";
  try {
    Canvas c = Canvas::pdf(bad, 100, 100);
    c.finish();
    FAIL() << "expected an error";
  } catch (const occ::Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
}
