// Metric plots: vector and raster output well-formed, sized as asked, data drawn in the series
// colours, bad input rejected with errors that name the problem, no file left on failure.
#include <cmath>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "exports/page.h"
#include "exports/plots.h"
#include "exports/png.h"
#include "scenes/error.h"
#include "tests/exports_fig/test_support.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

// Peer numbers from FACTS.md section 5 (1 s / 2 s / 3 s), the other steps missing.
MetricPlots peer_plots() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MetricPlots p;
  p.title = "4D occupancy forecasting on Occ3D-nuScenes";
  p.subtitle = "OccWorld convention: no visibility mask, absent class = 1";
  p.miou.title = "mIoU over horizon";
  p.miou.seconds = {0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
  p.miou.series = {{"copy last frame", {nan, 14.91, nan, 10.54, nan, 8.52}},
                   {"OccWorld-O", {nan, 25.78, nan, 15.14, nan, 10.51}},
                   {"OccLLaMA-O", {nan, 25.05, nan, 19.49, nan, 15.26}},
                   {"DOME-O", {40.2, 35.11, 30.1, 25.89, 23.0, 20.29}}};
  p.iou = p.miou;
  p.iou.title = "IoU over horizon";
  p.iou.y_label = "IoU (%)";
  p.iou.series = {{"copy last frame", {nan, 24.47, nan, 19.77, nan, 17.31}},
                  {"OccWorld-O", {nan, 34.63, nan, 25.07, nan, 20.18}},
                  {"OccLLaMA-O", {nan, 34.56, nan, 28.53, nan, 24.41}},
                  {"DOME-O", {48.0, 43.99, 39.0, 35.36, 32.0, 29.74}}};
  p.classes.title = "Per-class IoU at 1 s";
  p.classes.methods = {"copy", "warp"};
  for (int c = 0; c < kNumSemanticClasses; ++c) p.classes.class_ids.push_back(c);
  p.classes.iou.resize(2);
  for (int c = 0; c < kNumSemanticClasses; ++c) {
    p.classes.iou[0].push_back(c == 9 ? nan : 5.0 + 3.0 * c);
    p.classes.iou[1].push_back(c == 9 ? nan : 8.0 + 3.5 * c);
  }
  return p;
}

int count_color(const ImageRGBA& img, int r, int g, int b, int tol) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.at(x, y);
      if (std::abs(p[0] - r) <= tol && std::abs(p[1] - g) <= tol && std::abs(p[2] - b) <= tol) ++n;
    }
  return n;
}

TEST(Plots, SvgIsWellFormedVectorWithTextGlyphsAndNoRaster) {
  fs::path dir = test::scratch_dir("plots_svg");
  write_metric_plots(dir / "metrics.svg", peer_plots());
  test::XmlSummary xml = test::parse_xml(dir / "metrics.svg");
  ASSERT_TRUE(xml.well_formed) << xml.error;
  EXPECT_EQ(xml.root, "svg");
  // Cairo keeps text as vector glyph outlines referenced by <use>; curves and bars are <path>s.
  EXPECT_GT(xml.elements["path"], 50);
  EXPECT_GT(xml.elements["use"], 200);
  EXPECT_EQ(xml.elements["image"], 0) << "a plot must not embed raster images";
}

TEST(Plots, PdfIsCompleteAndVector) {
  fs::path dir = test::scratch_dir("plots_pdf");
  write_metric_plots(dir / "metrics.pdf", peer_plots());
  std::string pdf = read_file(dir / "metrics.pdf");
  ASSERT_GT(pdf.size(), 1000u);
  EXPECT_EQ(pdf.substr(0, 5), "%PDF-");
  EXPECT_NE(pdf.rfind("%%EOF"), std::string::npos);
  EXPECT_NE(pdf.find("/Font"), std::string::npos) << "text must stay text (embedded fonts)";
  EXPECT_EQ(pdf.find("/Subtype /Image"), std::string::npos);
  if (test::have_program("pdfinfo")) {
    std::string info;
    ASSERT_EQ(test::run_command("pdfinfo " + (dir / "metrics.pdf").string(), &info), 0) << info;
    EXPECT_NE(info.find("Pages:           1"), std::string::npos) << info;
    EXPECT_NE(info.find("504 x"), std::string::npos) << info;  // 7 in wide
  }
}

TEST(Plots, PngHasRequestedDpiAndDrawsEverySeriesColour) {
  fs::path dir = test::scratch_dir("plots_png");
  PlotStyle style;
  style.dpi = 200;
  MetricPlots plots = peer_plots();
  write_metric_plots(dir / "metrics.png", plots, style);
  ImageRGBA img = read_png(dir / "metrics.png");
  EXPECT_EQ(img.width, page_pixels(504, 200));
  EXPECT_GT(img.height, img.width / 2);
  // Background white at the corner; Okabe-Ito blue (series 0) and vermillion (series 1) drawn.
  EXPECT_EQ(img.at(0, 0)[0], 255);
  EXPECT_GT(count_color(img, 0, 114, 178, 12), 500);
  EXPECT_GT(count_color(img, 213, 94, 0, 12), 500);
  // Higher DPI = proportionally more pixels, same layout.
  style.dpi = 100;
  write_metric_plots(dir / "metrics_100.png", plots, style);
  ImageRGBA small = read_png(dir / "metrics_100.png");
  EXPECT_EQ(small.width, page_pixels(504, 100));
  EXPECT_NEAR(double(img.height) / small.height, 2.0, 0.02);
}

TEST(Plots, DarkThemeHasDarkBackgroundAndLightText) {
  fs::path dir = test::scratch_dir("plots_dark");
  PlotStyle style;
  style.theme = PlotTheme::Dark;
  style.dpi = 150;
  write_horizon_chart(dir / "miou_dark.png", peer_plots().miou, style);
  ImageRGBA img = read_png(dir / "miou_dark.png");
  EXPECT_LT(img.at(0, 0)[0], 40);
  EXPECT_GT(count_color(img, 232, 232, 232, 20), 100);  // title and labels
}

TEST(Plots, SingleChartsWriteEveryFormat) {
  fs::path dir = test::scratch_dir("plots_single");
  MetricPlots p = peer_plots();
  for (const char* ext : {".svg", ".pdf", ".png"}) {
    write_horizon_chart(dir / (std::string("miou") + ext), p.miou);
    write_class_iou_chart(dir / (std::string("classes") + ext), p.classes);
    EXPECT_GT(fs::file_size(dir / (std::string("miou") + ext)), 1000u);
    EXPECT_GT(fs::file_size(dir / (std::string("classes") + ext)), 1000u);
  }
}

TEST(Plots, MismatchedSeriesIsAClearError) {
  MetricPlots p = peer_plots();
  p.miou.series[1].values.pop_back();
  fs::path dir = test::scratch_dir("plots_bad");
  try {
    write_metric_plots(dir / "bad.svg", p);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("OccWorld-O"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("5 values for 6"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "nothing may be written for invalid input";
  p = peer_plots();
  p.classes.iou[0].resize(3);
  EXPECT_THROW(write_metric_plots(dir / "bad.pdf", p), Error);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(Plots, BadPathsNameTheFile) {
  fs::path dir = test::scratch_dir("plots_paths");
  MetricPlots p = peer_plots();
  try {
    write_metric_plots(dir / "metrics.jpg", p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("metrics.jpg"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(".svg, .pdf or .png"), std::string::npos);
  }
  // A parent that is a file: cannot be created.
  write_text_atomic(dir / "file", "x");
  for (const char* name : {"file/m.svg", "file/m.pdf", "file/m.png"}) {
    try {
      write_metric_plots(dir / name, p);
      FAIL() << name;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(write_metric_plots(dir, p), Error);  // a folder
}

}  // namespace
}  // namespace occ
