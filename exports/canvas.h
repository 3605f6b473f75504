// 2D drawing for figures and video frames: text, rectangles, lines, raster panels and the class
// legend, on a raster surface (read back as an ImageRGBA) or a vector one (PDF, SVG; text and
// shapes stay vector, panels are embedded images). Coordinates are in user units with y down:
// pixels for a raster canvas at scale 1, points (1/72 in) for PDF/SVG. A raster canvas made with
// scale s maps one user unit to s pixels, so one layout in points renders at any DPI
// (s = dpi / 72) and matches the vector output exactly.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "scenes/classes.h"
#include "scenes/grid.h"
#include "scenes/image.h"

namespace occ {

struct Color {
  float r = 0, g = 0, b = 0, a = 1;  // 0..1, straight (not premultiplied) alpha

  static Color rgb8(uint8_t r, uint8_t g, uint8_t b, uint8_t a = 255) {
    return {r / 255.f, g / 255.f, b / 255.f, a / 255.f};
  }
  static Color from(Rgb c, float alpha = 1) {
    return {c.r / 255.f, c.g / 255.f, c.b / 255.f, alpha};
  }
  // 0xRRGGBBAA, the same packing as ImageRGBA's fill argument.
  static Color hex(uint32_t rgba) {
    return rgb8(uint8_t(rgba >> 24), uint8_t(rgba >> 16), uint8_t(rgba >> 8), uint8_t(rgba));
  }
  Color with_alpha(float alpha) const { return {r, g, b, alpha}; }
};

struct Rect {
  double x = 0, y = 0, w = 0, h = 0;
  double right() const { return x + w; }
  double bottom() const { return y + h; }
};

struct Point2 {
  double x = 0, y = 0;
};

enum class HAlign { Left, Center, Right };
// Where the anchor y sits: the top of the text's line box, its middle, the baseline, or the bottom.
enum class VAlign { Top, Middle, Baseline, Bottom };

struct TextStyle {
  double size = 14;  // font size in user units (em height)
  bool bold = false;
  bool italic = false;
  bool monospace = false;  // DejaVu Sans Mono: numbers that change per frame don't jitter
  Color color{0.1f, 0.1f, 0.1f, 1};
  HAlign halign = HAlign::Left;
  VAlign valign = VAlign::Top;
};

struct LineStyle {
  double width = 1;
  Color color{0, 0, 0, 1};
  std::vector<double> dashes;  // on/off lengths in user units; empty = solid
};

struct LegendStyle {
  double font_size = 13;
  double swatch = 13;        // square swatch side
  double gap = 6;            // swatch-to-text gap
  double item_spacing = 16;  // between items in a row
  double row_spacing = 6;    // between rows
  double padding = 8;        // inside the background box
  Color text{0.1f, 0.1f, 0.1f, 1};
  Color background{1, 1, 1, 0.85f};  // alpha 0 = no box
  Color swatch_border{0, 0, 0, 0.35f};
  double corner_radius = 5;
  // Items wrap into rows no wider than this (user units); <= 0 means one row. vertical = one item
  // per row.
  double max_width = 0;
  bool vertical = false;
  bool pretty_names = true;  // "driveable_surface" -> "driveable surface"
};

// One legend item: a swatch colour and its label. line = a short stroke instead of a square
// (trajectories), dashed for dashed strokes.
struct LegendItem {
  Color color;
  std::string label;
  bool line = false;
  bool dashed = false;
};

// Legend items for the given class ids (in the order given) in one palette.
std::vector<LegendItem> class_legend_items(const std::vector<int>& class_ids, Palette palette,
                                           bool pretty_names = true);
// Class ids 0..16 with at least one voxel in any of the histograms, ascending: the classes a
// legend should list for what was drawn.
std::vector<int> classes_present(const std::vector<ClassHistogram>& histograms);

class Canvas {
 public:
  // A raster canvas of width x height pixels, filled with background. scale: pixels per user
  // unit (see the file comment).
  static Canvas raster(int width_px, int height_px, Color background, double scale = 1);
  // A raster canvas that starts as a copy of image (scale 1).
  static Canvas raster(const ImageRGBA& image);
  // Vector canvases of width x height points. The file is written through a temporary and
  // appears only when finish() succeeds; a canvas destroyed unfinished leaves nothing behind.
  static Canvas pdf(const std::filesystem::path& path, double width_pt, double height_pt);
  static Canvas svg(const std::filesystem::path& path, double width_pt, double height_pt);

  Canvas(Canvas&&) noexcept;
  Canvas& operator=(Canvas&&) noexcept;
  ~Canvas();

  double width() const;   // user units
  double height() const;  // user units
  bool is_vector() const;

  // Shapes. radius > 0 rounds the corners.
  void fill_rect(const Rect& r, Color fill, double radius = 0);
  void stroke_rect(const Rect& r, const LineStyle& line, double radius = 0);
  void line(Point2 a, Point2 b, const LineStyle& style);
  void polyline(const std::vector<Point2>& points, const LineStyle& style, bool closed = false);
  void fill_circle(Point2 centre, double radius, Color fill);

  // Draws image scaled into dst. smooth=false keeps pixels crisp (nearest) when scaling.
  // On a raster canvas at scale 1 with dst the image's own size and integer position, this is a
  // straight copy (no resampling) and the fastest way to place a rendered panel.
  void image(const ImageRGBA& image, const Rect& dst, bool smooth = true);

  // Text. Returns the ink-independent box of the laid-out line (user units). Multi-line text is
  // not wrapped: one call draws one line.
  Rect text(std::string_view text, Point2 anchor, const TextStyle& style);
  // Width and height (ascent + descent) the text would take, without drawing it.
  Rect measure_text(std::string_view text, const TextStyle& style) const;

  // The legend: swatches and labels, laid out in rows (see LegendStyle). Returns its box;
  // measure_legend gives the same box without drawing.
  Rect legend(const std::vector<LegendItem>& items, Point2 top_left, const LegendStyle& style);
  Rect measure_legend(const std::vector<LegendItem>& items, const LegendStyle& style) const;

  // A title bar across the top of a panel: a translucent band of height band_h with the title
  // centred in it.
  void panel_title(const Rect& panel, std::string_view title, double band_h, const TextStyle& style,
                   Color band);

  // Clip further drawing to r until reset_clip().
  void clip(const Rect& r);
  void reset_clip();

  // Raster canvases: the pixels (straight alpha, RGBA, top row first). Throws on a vector canvas.
  ImageRGBA to_image() const;
  // Copies the pixels into out (resized as needed): no allocation when out already has the size.
  void to_image(ImageRGBA& out) const;
  // Raster canvases: the pixels in place, without a copy: Cairo's ARGB32, i.e. premultiplied
  // B, G, R, A bytes, height() rows of *stride bytes, top row first; valid until the next call
  // that draws. Throws on a vector canvas.
  const uint8_t* raster_pixels(int* stride) const;

  // Vector canvases: completes the document and renames it into place. Throws occ::Error naming
  // the file when it cannot be written. A no-op for raster canvases.
  void finish();

 private:
  struct Impl;
  explicit Canvas(std::unique_ptr<Impl> impl);
  static Canvas make_vector(const std::filesystem::path& path, double w, double h, bool pdf);
  std::unique_ptr<Impl> impl_;
};

}  // namespace occ
