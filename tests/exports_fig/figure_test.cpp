// Paper figures: the panel grid lands where the layout says (checked on the PNG's pixels and on
// the PDF rasterised by pdftoppm), SVG/PDF embed one image per panel with vector text, themes,
// cropping helpers, and clear errors for malformed specs and paths.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "exports/figure.h"
#include "exports/page.h"
#include "exports/png.h"
#include "scenes/error.h"
#include "tests/exports_fig/test_support.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

// A transparent panel with an opaque block of `rgb` in its middle (what a cropped render is).
ImageRGBA block_panel(int w, int h, uint32_t rgba) {
  ImageRGBA img(w, h, 0x00000000);
  for (int y = h / 4; y < 3 * h / 4; ++y)
    for (int x = w / 4; x < 3 * w / 4; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(rgba >> 24), p[1] = uint8_t(rgba >> 16), p[2] = uint8_t(rgba >> 8), p[3] = 255;
    }
  return img;
}

const uint32_t kRowColors[] = {0x0096f5ff, 0xff00ffff, 0x00af00ff};

FigureSpec grid_spec(int rows, int cols) {
  FigureSpec spec;
  spec.title = "Occupancy forecasts of scene-0001";
  spec.subtitle = "sample 0123456789ab · copy vs ground truth";
  const char* labels[] = {"Ground truth", "copy", "Diff"};
  for (int c = 0; c < cols; ++c) spec.column_titles.push_back("t = +" + std::to_string(c + 1) + ".0 s");
  for (int r = 0; r < rows; ++r) {
    FigureRow row;
    row.label = labels[r % 3];
    row.separated = r == 2;
    for (int c = 0; c < cols; ++c)
      row.cells.push_back({block_panel(300, 200, kRowColors[r % 3]), "mIoU 23.4 · ego 7.3 m"});
    spec.rows.push_back(row);
  }
  spec.legend = class_legend_items({4, 11, 16}, Palette::OccWorld);
  spec.legend.push_back({Color::rgb8(40, 220, 90), "ground-truth path", true, false});
  return spec;
}

bool near_rgb(const uint8_t* p, uint32_t rgba, int tol) {
  return std::abs(p[0] - int(rgba >> 24)) <= tol && std::abs(p[1] - int((rgba >> 16) & 255)) <= tol &&
         std::abs(p[2] - int((rgba >> 8) & 255)) <= tol;
}

// Checks, on an image of the page at `dpi`, that each panel's centre shows its row's block and
// that the gap left of each panel shows the page background.
void expect_panel_grid(const ImageRGBA& img, const FigureLayout& L, double dpi, uint32_t background) {
  const double s = dpi / 72.0;
  ASSERT_NEAR(img.width, L.width * s, 1.5);
  ASSERT_NEAR(img.height, L.height * s, 1.5);
  for (size_t r = 0; r < L.panels.size(); ++r)
    for (size_t c = 0; c < L.panels[r].size(); ++c) {
      const Rect& p = L.panels[r][c];
      int cx = int((p.x + p.w / 2) * s), cy = int((p.y + p.h / 2) * s);
      EXPECT_TRUE(near_rgb(img.at(cx, cy), kRowColors[r % 3], 12)) << "panel " << r << "," << c;
      int gx = int((p.x - 1.2) * s);  // inside the 3 pt column gap (or the row label margin)
      if (c > 0) {
        EXPECT_TRUE(near_rgb(img.at(gx, cy), background, 6)) << "gap left of " << r << "," << c;
      }
    }
  // Content runs along the middle of row 0: exactly one per column.
  int y = int((L.panels[0][0].y + L.panels[0][0].h / 2) * s), runs = 0;
  bool in = false;
  for (int x = 0; x < img.width; ++x) {
    bool content = near_rgb(img.at(x, y), kRowColors[0], 12);
    if (content && !in) ++runs;
    in = content;
  }
  EXPECT_EQ(runs, int(L.panels[0].size()));
}

TEST(Figure, PngHasTheExpectedPanelGrid) {
  fs::path dir = test::scratch_dir("figure_png");
  FigureSpec spec = grid_spec(3, 4);
  spec.dpi = 150;
  FigureLayout L = layout_figure(spec);
  ASSERT_EQ(L.panels.size(), 3u);
  ASSERT_EQ(L.panels[0].size(), 4u);
  // Panels of a row share their top; columns share their left edge; aspect is the images'.
  for (size_t c = 0; c < 4; ++c) {
    EXPECT_DOUBLE_EQ(L.panels[0][c].y, L.panels[0][0].y);
    EXPECT_DOUBLE_EQ(L.panels[1][c].x, L.panels[0][c].x);
    EXPECT_NEAR(L.panels[0][c].h / L.panels[0][c].w, 200.0 / 300.0, 0.02);
  }
  EXPECT_GT(L.panels[2][0].y - L.panels[1][0].bottom(), L.panels[1][0].y - L.panels[0][0].bottom())
      << "the separated diff row sits further down";
  EXPECT_GT(L.legend.y, L.panels[2][0].bottom());
  EXPECT_LT(L.title.bottom(), L.panels[0][0].y);
  write_figure(dir / "figure.png", spec);
  ImageRGBA img = read_png(dir / "figure.png");
  expect_panel_grid(img, L, spec.dpi, 0xffffffff);
}

TEST(Figure, DpiScalesPixelsNotLayout) {
  fs::path dir = test::scratch_dir("figure_dpi");
  FigureSpec spec = grid_spec(2, 3);
  spec.dpi = 100;
  write_figure(dir / "low.png", spec);
  spec.dpi = 300;
  write_figure(dir / "high.png", spec);
  ImageRGBA low = read_png(dir / "low.png"), high = read_png(dir / "high.png");
  EXPECT_EQ(low.width, page_pixels(504, 100));
  EXPECT_EQ(high.width, page_pixels(504, 300));
  EXPECT_NEAR(double(high.height) / low.height, 3.0, 0.03);
}

TEST(Figure, SvgEmbedsOnePanelImageEachWithVectorText) {
  fs::path dir = test::scratch_dir("figure_svg");
  FigureSpec spec = grid_spec(3, 4);
  write_figure(dir / "figure.svg", spec);
  test::XmlSummary xml = test::parse_xml(dir / "figure.svg");
  ASSERT_TRUE(xml.well_formed) << xml.error;
  EXPECT_EQ(xml.root, "svg");
  // One embedded PNG per panel (3 x 4); nothing else in the figure is raster.
  EXPECT_EQ(xml.elements["image"], 12);
  std::string text = read_file(dir / "figure.svg");
  size_t pngs = 0;
  for (size_t at = text.find("data:image/png;base64"); at != std::string::npos;
       at = text.find("data:image/png;base64", at + 1))
    ++pngs;
  EXPECT_EQ(pngs, 12u);
  EXPECT_GT(xml.elements["use"], 100) << "titles, captions and legend are vector glyphs";
}

TEST(Figure, PdfIsVectorWithEmbeddedPanelsAndRasterisesToTheSameGrid) {
  fs::path dir = test::scratch_dir("figure_pdf");
  FigureSpec spec = grid_spec(3, 4);
  write_figure(dir / "figure.pdf", spec);
  std::string pdf = read_file(dir / "figure.pdf");
  EXPECT_EQ(pdf.substr(0, 5), "%PDF-");
  EXPECT_NE(pdf.rfind("%%EOF"), std::string::npos);
  EXPECT_NE(pdf.find("/Subtype /Image"), std::string::npos);
  EXPECT_NE(pdf.find("/Font"), std::string::npos);
  if (!test::have_program("pdftoppm")) GTEST_SKIP() << "pdftoppm (poppler-utils) not installed";
  std::string log;
  ASSERT_EQ(test::run_command("pdftoppm -png -r 100 -singlefile " + (dir / "figure.pdf").string() + " " +
                                  (dir / "raster").string(),
                              &log),
            0)
      << log;
  ImageRGBA img = read_png(dir / "raster.png");
  expect_panel_grid(img, layout_figure(spec), 100, 0xffffffff);
}

TEST(Figure, DarkThemeAndPanelBackgrounds) {
  fs::path dir = test::scratch_dir("figure_dark");
  FigureSpec spec = grid_spec(2, 2);
  spec.theme = FigureTheme::Dark;
  spec.dpi = 100;
  write_figure(dir / "dark.png", spec);
  ImageRGBA img = read_png(dir / "dark.png");
  EXPECT_LT(img.at(1, 1)[0], 30);
  FigureLayout L = layout_figure(spec);
  const Rect& p = L.panels[0][0];
  // Just inside a panel's corner: the panel box, lighter than the page, not the block.
  const uint8_t* inside = img.at(int((p.x + p.w * 0.1) * 100 / 72), int((p.y + p.h * 0.1) * 100 / 72));
  EXPECT_GT(inside[0], img.at(1, 1)[0]);
  EXPECT_LT(inside[0], 60);
}

TEST(Figure, CropHelpersFindContent) {
  ImageRGBA img = block_panel(40, 20, 0xff0000ff);
  auto b = content_bounds(img);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->x0, 10);
  EXPECT_EQ(b->x1, 30);
  EXPECT_EQ(b->y0, 5);
  EXPECT_EQ(b->y1, 15);
  EXPECT_FALSE(content_bounds(ImageRGBA(8, 8, 0x00000000)));
  PixelRect u = union_bounds(*b, PixelRect{0, 0, 12, 8});
  EXPECT_EQ(u.x0, 0);
  EXPECT_EQ(u.y1, 15);
  ImageRGBA c = crop_image(img, *b);
  EXPECT_EQ(c.width, 20);
  EXPECT_EQ(c.height, 10);
  EXPECT_EQ(c.at(0, 0)[3], 255);
  EXPECT_THROW(crop_image(img, PixelRect{50, 50, 60, 60}), Error);
}

TEST(Figure, MalformedSpecsAreClearErrors) {
  FigureSpec spec = grid_spec(2, 3);
  spec.rows[1].cells.pop_back();
  try {
    layout_figure(spec);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("row 'copy' has 2 panels"), std::string::npos) << e.what();
  }
  spec = grid_spec(2, 3);
  spec.rows[1].cells[2].image = block_panel(10, 10, 0xffffffff);
  EXPECT_THROW(layout_figure(spec), Error);
  spec = grid_spec(2, 3);
  spec.column_titles.pop_back();
  EXPECT_THROW(layout_figure(spec), Error);
  spec = grid_spec(2, 12);
  spec.width_pt = 100;
  EXPECT_THROW(layout_figure(spec), Error);
  EXPECT_THROW(layout_figure(FigureSpec{}), Error);
}

TEST(Figure, BadPathsNameTheFileAndLeaveNothing) {
  fs::path dir = test::scratch_dir("figure_paths");
  FigureSpec spec = grid_spec(2, 2);
  try {
    write_figure(dir / "figure.tiff", spec);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("figure.tiff"), std::string::npos);
  }
  write_text_atomic(dir / "file", "x");
  for (const char* name : {"file/f.png", "file/f.pdf", "file/f.svg"})
    EXPECT_THROW(write_figure(dir / name, spec), Error) << name;
  // A malformed spec never touches the disk, even for an existing file.
  write_text_atomic(dir / "keep.pdf", "old");
  spec.rows[0].cells.pop_back();
  EXPECT_THROW(write_figure(dir / "keep.pdf", spec), Error);
  EXPECT_EQ(read_file(dir / "keep.pdf"), "old");
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u) << "no temporaries left behind";
}

}  // namespace
}  // namespace occ
