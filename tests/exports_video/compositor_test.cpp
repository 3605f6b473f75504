// VideoCompositor: panel rectangles tile the frame between header and footer; panels are copied
// unscaled; titles, captions and legend land where expected. Writes the composed frame to
// $OCC_TEST_OUT (or the build folder) for a person to look at.
#include <gtest/gtest.h>

#include "exports/png.h"
#include "exports/video_compositor.h"
#include "scenes/error.h"

using namespace occ;

namespace {

std::vector<LegendItem> legend() {
  auto items = class_legend_items({0, 1, 4, 7, 11, 13, 14, 15, 16}, Palette::OccWorld);
  items.push_back({Color::rgb8(40, 220, 90), "ground-truth trajectory", true, false});
  items.push_back({Color::rgb8(255, 200, 0), "predicted trajectory", true, true});
  return items;
}

bool overlaps(const PanelRect& a, const PanelRect& b) {
  return a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
}

}  // namespace

TEST(VideoCompositor, PanelsTileTheFrame) {
  for (auto [n, arrangement] : std::vector<std::pair<int, PanelArrangement>>{
           {1, PanelArrangement::Row}, {2, PanelArrangement::Row}, {3, PanelArrangement::Row},
           {5, PanelArrangement::Grid}}) {
    VideoCompositor c(1920, 1080, n, arrangement, legend());
    ASSERT_EQ(c.panel_count(), n);
    for (int i = 0; i < n; ++i) {
      const PanelRect& r = c.panel(i);
      EXPECT_GE(r.x, 0);
      EXPECT_GE(r.y, 40) << "below the header";
      EXPECT_LE(r.x + r.w, 1920);
      EXPECT_LE(r.y + r.h, 1080 - 30) << "above the footer";
      if (arrangement == PanelArrangement::Row) {
        EXPECT_GT(r.w * n, 1920 * 9 / 10) << "fills the width";
      }
      for (int j = 0; j < i; ++j) EXPECT_FALSE(overlaps(r, c.panel(j)));
    }
  }
  EXPECT_THROW(VideoCompositor(100, 100, 9, PanelArrangement::Row, legend()), Error);
}

TEST(VideoCompositor, ComposesPanelsTitlesCaptionsAndLegend) {
  VideoCompositor c(1280, 720, 2, PanelArrangement::Row, legend());
  std::vector<ImageRGBA> panels;
  for (int i = 0; i < 2; ++i)
    panels.emplace_back(c.panel(i).w, c.panel(i).h, i == 0 ? 0x87b5e0ffu : 0xc8d8a0ffu);
  std::vector<PanelOverlay> overlays(2);
  overlays[0].title = "Ground truth";
  overlays[0].caption = "ego 8.2 m/s";
  overlays[1].title = "warp";
  overlays[1].caption = "mIoU 31.2  IoU 52.8";
  overlays[1].note = "made at t = 4.0 s";
  FrameOverlay f;
  f.heading = "scene-0003";
  f.subheading = "frame 12 / 40";
  f.time_label = "t = +1.0 s";
  f.phase = VideoPhase::Future;
  f.right_text = "forecast 1.0 s ahead\nOccWorld convention";
  f.timeline_steps = 10;
  f.timeline_history = 4;
  f.timeline_current = 5;
  ImageRGBA out;
  c.compose({&panels[0], &panels[1]}, overlays, f, out);
  ASSERT_EQ(out.width, 1280);
  ASSERT_EQ(out.height, 720);

  // Panel centres are the panel images, untouched.
  for (int i = 0; i < 2; ++i) {
    const PanelRect& r = c.panel(i);
    const uint8_t* p = out.at(r.x + r.w / 2, r.y + r.h / 2);
    EXPECT_EQ(p[0], panels[size_t(i)].pixels[0]);
    EXPECT_EQ(p[1], panels[size_t(i)].pixels[1]);
    // The title band darkens the panel's top rows; some of its pixels are bright text.
    int dark = 0, bright = 0;
    for (int x = r.x; x < r.x + r.w; ++x)
      for (int y = r.y + 2; y < r.y + 24; ++y) {
        const uint8_t* q = out.at(x, y);
        if (q[0] < panels[size_t(i)].pixels[0] / 2) ++dark;
        if (q[0] > 230 && q[1] > 230 && q[2] > 230) ++bright;
      }
    EXPECT_GT(dark, r.w * 10) << "title band of panel " << i;
    EXPECT_GT(bright, 50) << "title text of panel " << i;
  }
  // The footer holds every class swatch.
  for (int id : {0, 1, 4, 7, 11, 16}) {
    const Rgb want = class_color(id, Palette::OccWorld);
    bool found = false;
    const int y0 = c.panel(0).y + c.panel(0).h;
    for (int y = y0; y < 720 && !found; ++y)
      for (int x = 0; x < 1280 && !found; ++x) {
        const uint8_t* q = out.at(x, y);
        found = std::abs(q[0] - want.r) < 3 && std::abs(q[1] - want.g) < 3 && std::abs(q[2] - want.b) < 3;
      }
    EXPECT_TRUE(found) << class_name(id);
  }
  // The header's future pill is amber.
  bool amber = false;
  for (int y = 0; y < c.panel(0).y && !amber; ++y)
    for (int x = 0; x < 1280 && !amber; ++x) {
      const uint8_t* q = out.at(x, y);
      amber = q[0] == 0xf5 && q[1] == 0xa5 && q[2] == 0x24;
    }
  EXPECT_TRUE(amber);

  const char* dir = std::getenv("OCC_TEST_OUT");
  write_png(std::filesystem::path(dir ? dir : OCC_BINARY_DIR) / "video_compositor_sample.png", out);

  // The frame left in the canvas for the encoder (B, G, R, A, opaque) is the same picture.
  const FrameBgra bgra = c.compose({&panels[0], &panels[1]}, overlays, f);
  ASSERT_EQ(bgra.width, 1280);
  ASSERT_EQ(bgra.height, 720);
  ASSERT_GE(bgra.stride, 1280 * 4);
  int differing = 0;
  for (int y = 0; y < 720; ++y)
    for (int x = 0; x < 1280; ++x) {
      const uint8_t* q = bgra.pixels + size_t(y) * size_t(bgra.stride) + 4 * size_t(x);
      const uint8_t* p = out.at(x, y);
      differing += q[0] != p[2] || q[1] != p[1] || q[2] != p[0] || q[3] != 255 || p[3] != 255;
    }
  EXPECT_EQ(differing, 0);
}
