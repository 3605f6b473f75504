// The paper figure of occupancy forecasting: a grid of rendered panels, rows (ground truth, each
// forecaster, the diff) by columns (time steps), with column titles, row labels, a caption under
// every panel, a title and a legend, written as PNG, PDF or SVG (panels embedded as images, text
// and legend vector). The caller renders the panels; this file only lays them out, so exports
// stays independent of the renderer and of the metrics.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "exports/canvas.h"
#include "scenes/image.h"

namespace occ {

struct FigureCell {
  ImageRGBA image;      // the rendered panel; transparent pixels show the figure background
  std::string caption;  // one line under the panel, e.g. "+1.0 s · ego 7.3 m · mIoU 23.4"
};

struct FigureRow {
  std::string label;  // left of the row, e.g. "Ground truth", "OccLLaMA", "Diff"
  std::vector<FigureCell> cells;
  bool separated = false;  // a thin rule above the row (sets the diff row apart)
};

enum class FigureTheme { Light, Dark };

struct FigureSpec {
  std::string title;
  std::string subtitle;                    // smaller, muted line under the title
  std::vector<std::string> column_titles;  // one per column (may be empty)
  std::vector<FigureRow> rows;             // every row has one cell per column
  std::vector<LegendItem> legend;          // under the grid; empty = none
  FigureTheme theme = FigureTheme::Light;
  double width_pt = 504;  // page width in points (504 = 7 in, a two-column paper's text width)
  double dpi = 300;       // PNG output, and the resolution panels should be rendered at
  double font_size = 7;   // points
  double column_gap_pt = 3;
  double row_gap_pt = 3;
  bool panel_background = true;  // a faint box behind each panel, so cells read as cells
};

// Where everything goes on the page (points): computed from the spec and the panels' aspect
// ratio, shared by the writer and the tests.
struct FigureLayout {
  double width = 0, height = 0;
  Rect title, subtitle;
  std::vector<Rect> column_titles;
  std::vector<Rect> row_labels;
  std::vector<std::vector<Rect>> panels;    // [row][column]
  std::vector<std::vector<Rect>> captions;  // [row][column]
  Rect legend;
};

// Panel width in points for a spec (all panels share it); panels' height follows their aspect.
// Needs only the rows' labels and cell counts, not the images: call it to size the renders.
double figure_panel_width(const FigureSpec& spec);
// Throws occ::Error("figure", ...) for ragged rows, empty or differently sized panels, a width
// that leaves no room for panels, or a non-positive dpi/font size.
FigureLayout layout_figure(const FigureSpec& spec);

// Writes the figure; the extension picks PNG (at spec.dpi), PDF or SVG. Atomic; errors name the
// path.
void write_figure(const std::filesystem::path& path, const FigureSpec& spec);

// Cropping to content: the bounding box of pixels with alpha > threshold (nullopt when none),
// the union of several, and a crop that clamps to the image.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // half-open [x0, x1) x [y0, y1)
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};
std::optional<PixelRect> content_bounds(const ImageRGBA& image, int alpha_threshold = 8);
PixelRect union_bounds(const PixelRect& a, const PixelRect& b);
ImageRGBA crop_image(const ImageRGBA& image, const PixelRect& rect);

}  // namespace occ
