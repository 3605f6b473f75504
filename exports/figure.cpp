#include "exports/figure.h"

#include <algorithm>
#include <cmath>

#include "exports/page.h"
#include "scenes/error.h"

namespace occ {
namespace {

struct ThemeColors {
  Color background, text, muted, panel, rule, legend_background;
};

ThemeColors theme_of(FigureTheme t) {
  if (t == FigureTheme::Dark)
    return {Color::hex(0x0f1115ff), Color::hex(0xeceff1ff), Color::hex(0xa7adb3ff),
            Color::hex(0x1b1f25ff), Color::hex(0x3a4048ff), Color{0, 0, 0, 0}};
  return {Color::hex(0xffffffff), Color::hex(0x161616ff), Color::hex(0x5f6368ff),
          Color::hex(0xf3f4f6ff), Color::hex(0xc8ccd0ff), Color{0, 0, 0, 0}};
}

TextStyle style_of(const FigureSpec& spec, const ThemeColors& theme, double scale,
                   bool bold = false) {
  TextStyle t;
  t.size = spec.font_size * scale;
  t.bold = bold;
  t.color = theme.text;
  return t;
}

LegendStyle legend_style_of(const FigureSpec& spec, const ThemeColors& theme, double max_width) {
  const double fs = spec.font_size;
  LegendStyle l;
  l.font_size = fs * 0.95;
  l.swatch = fs * 0.95;
  l.gap = fs * 0.4;
  l.item_spacing = fs * 1.1;
  l.row_spacing = fs * 0.35;
  l.padding = fs * 0.3;
  l.text = theme.text;
  l.background = theme.legend_background;
  l.swatch_border = theme.muted.with_alpha(0.45f);
  l.corner_radius = 0;
  l.max_width = max_width;
  l.pretty_names = true;
  return l;
}

// Text metrics need a canvas; a 1 x 1 raster at scale 1 measures in points like the page does.
Canvas& measuring_canvas() {
  thread_local Canvas canvas = Canvas::raster(1, 1, Color{1, 1, 1, 1});
  return canvas;
}

// Rounds a coordinate in points to the PNG's pixel grid, so panels land on whole pixels.
double snap(double pt, double dpi) {
  return std::round(pt * dpi / 72.0) * 72.0 / dpi;
}

// Rows, columns and page parameters; panel images are checked separately (the panel width is
// needed before the panels are rendered).
void check_structure(const FigureSpec& spec) {
  if (spec.rows.empty()) throw Error("figure", "no rows");
  const size_t cols = spec.rows.front().cells.size();
  if (cols == 0) throw Error("figure", "row '" + spec.rows.front().label + "' has no panels");
  for (const FigureRow& row : spec.rows)
    if (row.cells.size() != cols)
      throw Error("figure", "row '" + row.label + "' has " + std::to_string(row.cells.size()) +
                                " panels, the first row has " + std::to_string(cols));
  if (!spec.column_titles.empty() && spec.column_titles.size() != cols)
    throw Error("figure", std::to_string(spec.column_titles.size()) + " column titles for " +
                              std::to_string(cols) + " columns");
  if (!(spec.dpi >= 10 && spec.dpi <= 2400)) throw Error("figure", "dpi must be in 10..2400");
  if (!(spec.font_size > 1 && spec.font_size < 72))
    throw Error("figure", "font size must be in 1..72 points");
  if (!(spec.width_pt >= 72 && spec.width_pt <= 14400))
    throw Error("figure", "width must be 1..200 in");
}

void check_spec(const FigureSpec& spec) {
  check_structure(spec);
  const size_t cols = spec.rows.front().cells.size();
  const ImageRGBA& first = spec.rows.front().cells.front().image;
  if (first.empty())
    throw Error("figure", "panel 1 of row '" + spec.rows.front().label + "' is empty");
  for (const FigureRow& row : spec.rows) {
    for (size_t c = 0; c < cols; ++c)
      if (row.cells[c].image.width != first.width || row.cells[c].image.height != first.height)
        throw Error("figure", "panel " + std::to_string(c + 1) + " of row '" + row.label + "' is " +
                                  std::to_string(row.cells[c].image.width) + " x " +
                                  std::to_string(row.cells[c].image.height) + ", the first is " +
                                  std::to_string(first.width) + " x " +
                                  std::to_string(first.height));
  }
}

double row_label_width(const FigureSpec& spec, const ThemeColors& theme) {
  double w = 0;
  TextStyle t = style_of(spec, theme, 1.0, true);
  for (const FigureRow& r : spec.rows)
    w = std::max(w, measuring_canvas().measure_text(r.label, t).w);
  return w > 0 ? w + spec.font_size * 0.8 : 0;
}

}  // namespace

double figure_panel_width(const FigureSpec& spec) {
  check_structure(spec);
  const ThemeColors theme = theme_of(spec.theme);
  const double margin = spec.font_size * 0.8;
  const size_t cols = spec.rows.front().cells.size();
  double w = (spec.width_pt - 2 * margin - row_label_width(spec, theme) -
              double(cols - 1) * spec.column_gap_pt) /
             double(cols);
  if (w < spec.font_size * 3)
    throw Error("figure", "a page " + std::to_string(int(spec.width_pt)) +
                              " pt wide leaves no room for " + std::to_string(cols) +
                              " columns of panels");
  return w;
}

FigureLayout layout_figure(const FigureSpec& spec) {
  check_spec(spec);
  const ThemeColors theme = theme_of(spec.theme);
  const double fs = spec.font_size, dpi = spec.dpi;
  const double margin = fs * 0.8;
  const size_t cols = spec.rows.front().cells.size();
  const ImageRGBA& first = spec.rows.front().cells.front().image;
  const double label_w = row_label_width(spec, theme);
  const double pw = figure_panel_width(spec);
  const double ph = pw * double(first.height) / double(first.width);
  Canvas& m = measuring_canvas();

  FigureLayout L;
  L.width = spec.width_pt;
  double y = margin;
  // Step 1: title and subtitle, centred.
  if (!spec.title.empty()) {
    Rect r = m.measure_text(spec.title, style_of(spec, theme, 1.3, true));
    L.title = {(L.width - r.w) / 2, y, r.w, r.h};
    y += r.h + fs * 0.15;
  }
  if (!spec.subtitle.empty()) {
    Rect r = m.measure_text(spec.subtitle, style_of(spec, theme, 0.9));
    L.subtitle = {(L.width - r.w) / 2, y, r.w, r.h};
    y += r.h;
  }
  if (!spec.title.empty() || !spec.subtitle.empty()) y += fs * 0.6;

  // Step 2: column titles over the panels.
  const double grid_x = margin + label_w;
  auto col_x = [&](size_t c) { return snap(grid_x + double(c) * (pw + spec.column_gap_pt), dpi); };
  if (!spec.column_titles.empty()) {
    double h = 0;
    for (size_t c = 0; c < cols; ++c) {
      Rect r = m.measure_text(spec.column_titles[c], style_of(spec, theme, 1.0, true));
      L.column_titles.push_back({col_x(c) + (pw - r.w) / 2, y, r.w, r.h});
      h = std::max(h, r.h);
    }
    y += h + fs * 0.3;
  }

  // Step 3: rows of panels with a caption line under each.
  TextStyle caption = style_of(spec, theme, 0.82);
  const double caption_h = m.measure_text("Ag", caption).h;
  bool any_caption = false;
  for (const FigureRow& row : spec.rows)
    for (const FigureCell& cell : row.cells) any_caption |= !cell.caption.empty();
  for (size_t r = 0; r < spec.rows.size(); ++r) {
    if (r > 0) y += spec.row_gap_pt + (spec.rows[r].separated ? fs * 0.6 : 0);
    const double top = snap(y, dpi);
    std::vector<Rect> panels, captions;
    for (size_t c = 0; c < cols; ++c) {
      panels.push_back({col_x(c), top, snap(pw, dpi), snap(ph, dpi)});
      captions.push_back(
          {col_x(c), top + snap(ph, dpi) + fs * 0.12, pw, any_caption ? caption_h : 0});
    }
    Rect label = m.measure_text(spec.rows[r].label, style_of(spec, theme, 1.0, true));
    L.row_labels.push_back({margin, top + ph / 2 - label.h / 2, label.w, label.h});
    L.panels.push_back(panels);
    L.captions.push_back(captions);
    y = top + snap(ph, dpi) + (any_caption ? caption_h + fs * 0.2 : 0);
  }

  // Step 4: the legend, centred under the grid, wrapping to the grid's width.
  if (!spec.legend.empty()) {
    y += fs * 0.7;
    const double grid_w = double(cols) * pw + double(cols - 1) * spec.column_gap_pt;
    Rect r = m.measure_legend(spec.legend, legend_style_of(spec, theme, grid_w));
    L.legend = {grid_x + (grid_w - r.w) / 2, y, r.w, r.h};
    y += r.h;
  }
  L.height = snap(y + margin, dpi);
  return L;
}

void write_figure(const std::filesystem::path& path, const FigureSpec& spec) {
  page_format_for_path(path);  // a bad extension fails before any work
  const FigureLayout L = layout_figure(spec);
  const ThemeColors theme = theme_of(spec.theme);
  const double fs = spec.font_size;
  write_page(path, L.width, L.height, theme.background, spec.dpi, [&](Canvas& c) {
    if (!spec.title.empty())
      c.text(spec.title, {L.title.x, L.title.y}, style_of(spec, theme, 1.3, true));
    if (!spec.subtitle.empty()) {
      TextStyle t = style_of(spec, theme, 0.9);
      t.color = theme.muted;
      c.text(spec.subtitle, {L.subtitle.x, L.subtitle.y}, t);
    }
    for (size_t i = 0; i < L.column_titles.size(); ++i)
      c.text(spec.column_titles[i], {L.column_titles[i].x, L.column_titles[i].y},
             style_of(spec, theme, 1.0, true));
    TextStyle caption = style_of(spec, theme, 0.82);
    caption.color = theme.muted;
    caption.halign = HAlign::Center;
    for (size_t r = 0; r < spec.rows.size(); ++r) {
      const FigureRow& row = spec.rows[r];
      if (row.separated) {
        const double ry = L.panels[r].front().y - spec.row_gap_pt / 2 - fs * 0.3;
        c.line({L.row_labels[r].x, ry}, {L.panels[r].back().right(), ry},
               LineStyle{0.5, theme.rule, {}});
      }
      c.text(row.label, {L.row_labels[r].x, L.row_labels[r].y}, style_of(spec, theme, 1.0, true));
      for (size_t col = 0; col < row.cells.size(); ++col) {
        const Rect& p = L.panels[r][col];
        if (spec.panel_background) c.fill_rect(p, theme.panel, fs * 0.25);
        c.image(row.cells[col].image, p, true);
        if (!row.cells[col].caption.empty()) {
          // A caption wider than its panel shrinks (down to 70%) rather than run into the next.
          TextStyle fit = caption;
          const double w = c.measure_text(row.cells[col].caption, fit).w;
          if (w > p.w) fit.size *= std::max(0.7, p.w / w);
          c.text(row.cells[col].caption, {p.x + p.w / 2, L.captions[r][col].y}, fit);
        }
      }
    }
    if (!spec.legend.empty()) {
      const double grid_w = L.panels[0].back().right() - L.panels[0].front().x;
      c.legend(spec.legend, {L.legend.x, L.legend.y}, legend_style_of(spec, theme, grid_w));
    }
  });
}

std::optional<PixelRect> content_bounds(const ImageRGBA& image, int alpha_threshold) {
  PixelRect r{image.width, image.height, 0, 0};
  bool any = false;
  for (int y = 0; y < image.height; ++y) {
    const uint8_t* row = image.at(0, y);
    int first = -1, last = -1;
    for (int x = 0; x < image.width; ++x)
      if (row[4 * x + 3] > alpha_threshold) {
        if (first < 0) first = x;
        last = x;
      }
    if (first < 0) continue;
    any = true;
    r.x0 = std::min(r.x0, first);
    r.x1 = std::max(r.x1, last + 1);
    r.y0 = std::min(r.y0, y);
    r.y1 = std::max(r.y1, y + 1);
  }
  if (!any) return std::nullopt;
  return r;
}

PixelRect union_bounds(const PixelRect& a, const PixelRect& b) {
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

ImageRGBA crop_image(const ImageRGBA& image, const PixelRect& rect) {
  PixelRect r{std::clamp(rect.x0, 0, image.width), std::clamp(rect.y0, 0, image.height),
              std::clamp(rect.x1, 0, image.width), std::clamp(rect.y1, 0, image.height)};
  if (r.width() <= 0 || r.height() <= 0) throw Error("figure", "crop rectangle outside the image");
  ImageRGBA out(r.width(), r.height());
  for (int y = 0; y < out.height; ++y)
    std::copy_n(image.at(r.x0, r.y0 + y), size_t(out.width) * 4, out.at(0, y));
  return out;
}

}  // namespace occ
