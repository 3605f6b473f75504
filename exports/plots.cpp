#include "exports/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "exports/page.h"
#include "scenes/error.h"

namespace occ {
namespace {

// Theme colours: a quiet frame so that the data carries the contrast.
struct Theme {
  Color background, text, muted, axis, grid, legend_background;
};

Theme theme_of(PlotTheme t) {
  if (t == PlotTheme::Dark)
    return {Color::hex(0x121519ff), Color::hex(0xe8e8e8ff), Color::hex(0x9aa0a6ff),
            Color::hex(0xb0b4b8ff), Color::hex(0x2f353bff), Color::hex(0x121519e0)};
  return {Color::hex(0xffffffff), Color::hex(0x1a1a1aff), Color::hex(0x6b6b6bff),
          Color::hex(0x3a3a3aff), Color::hex(0xe4e4e4ff), Color::hex(0xffffffe6)};
}

// Okabe-Ito: distinguishable with colour-vision deficiencies; black is left out because it is
// the axis colour (and invisible on the dark theme).
Color series_color(size_t i) {
  static const uint32_t colors[] = {0x0072b2ff, 0xd55e00ff, 0x009e73ff, 0xcc79a7ff,
                                    0xe69f00ff, 0x56b4e9ff, 0x8c8c8cff, 0xf0e442ff};
  return Color::hex(colors[i % 8]);
}
// Past the eight colours, dash patterns keep curves apart (and in grayscale print).
std::vector<double> series_dashes(size_t i, double unit) {
  switch ((i / 8) % 3) {
    case 1:
      return {3 * unit, 1.5 * unit};
    case 2:
      return {0.6 * unit, 1.4 * unit};
    default:
      return {};
  }
}

std::string format_value(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// "Nice" ticks over [0, max]: a step of 1, 2, 2.5 or 5 times a power of ten, about `target` ticks.
std::vector<double> nice_ticks(double max_value, int target, double* top) {
  if (!(max_value > 0)) max_value = 1;
  double raw = max_value / target;
  double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  double end = std::ceil(max_value / step - 1e-9) * step;
  std::vector<double> ticks;
  for (int n = 0; n * step <= end + step * 1e-6; ++n) ticks.push_back(n * step);
  *top = end;
  return ticks;
}

int tick_decimals(const std::vector<double>& ticks) {
  if (ticks.size() < 2) return 0;
  double step = ticks[1] - ticks[0];
  return step >= 1 - 1e-9 ? 0 : step >= 0.1 - 1e-9 ? 1 : 2;
}

double max_finite(const std::vector<std::vector<double>>& rows) {
  double m = 0;
  for (const auto& r : rows)
    for (double v : r)
      if (std::isfinite(v)) m = std::max(m, v);
  return m;
}

std::string pretty_class(int id) {
  std::string s(class_name(id));
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

TextStyle text_style(const PlotStyle& style, const Theme& theme, double scale = 1,
                     bool bold = false) {
  TextStyle t;
  t.size = style.font_size * scale;
  t.bold = bold;
  t.color = theme.text;
  return t;
}

LegendStyle legend_style(const PlotStyle& style, const Theme& theme) {
  LegendStyle l;
  l.font_size = style.font_size * 0.9;
  l.swatch = style.font_size * 0.8;
  l.gap = style.font_size * 0.4;
  l.item_spacing = style.font_size * 1.0;
  l.row_spacing = style.font_size * 0.3;
  l.padding = style.font_size * 0.45;
  l.text = theme.text;
  l.background = theme.legend_background;
  l.swatch_border = Color{0, 0, 0, 0};
  l.corner_radius = style.font_size * 0.3;
  l.pretty_names = false;
  return l;
}

// Draws a title centred over `area` and returns the height it used.
double draw_title(Canvas& c, const Rect& area, const std::string& title, const PlotStyle& style,
                  const Theme& theme) {
  if (title.empty()) return 0;
  TextStyle t = text_style(style, theme, 1.15, true);
  t.halign = HAlign::Center;
  Rect box = c.text(title, {area.x + area.w / 2, area.y}, t);
  return box.h + style.font_size * 0.5;
}

}  // namespace

void validate(const HorizonChart& chart) {
  if (chart.seconds.empty()) throw Error("plot", "'" + chart.title + "': no horizon steps");
  if (chart.series.empty()) throw Error("plot", "'" + chart.title + "': no series");
  for (double s : chart.seconds)
    if (!std::isfinite(s)) throw Error("plot", "'" + chart.title + "': non-finite horizon value");
  for (const auto& s : chart.series)
    if (s.values.size() != chart.seconds.size())
      throw Error("plot", "'" + chart.title + "': series '" + s.label + "' has " +
                              std::to_string(s.values.size()) + " values for " +
                              std::to_string(chart.seconds.size()) + " horizon steps");
}

void validate(const ClassIoUChart& chart) {
  if (chart.class_ids.empty()) throw Error("plot", "'" + chart.title + "': no classes");
  if (chart.methods.empty() || chart.iou.size() != chart.methods.size())
    throw Error("plot", "'" + chart.title + "': need one row of values per method");
  for (int id : chart.class_ids)
    if (id < 0 || id >= kNumSemanticClasses)
      throw Error("plot", "class id " + std::to_string(id) + " outside 0..16");
  for (size_t m = 0; m < chart.iou.size(); ++m)
    if (chart.iou[m].size() != chart.class_ids.size())
      throw Error("plot", "'" + chart.title + "': method '" + chart.methods[m] + "' has " +
                              std::to_string(chart.iou[m].size()) + " values for " +
                              std::to_string(chart.class_ids.size()) + " classes");
}

void draw_horizon_chart(Canvas& c, const Rect& area, const HorizonChart& chart,
                        const PlotStyle& style) {
  validate(chart);
  const Theme theme = theme_of(style.theme);
  const double fs = style.font_size;
  TextStyle tick = text_style(style, theme, 0.9);
  tick.color = theme.muted;

  // Step 1: vertical budget: title, y label, plot, tick labels, x label.
  double top = area.y + draw_title(c, area, chart.title, style, theme);
  std::vector<std::vector<double>> values;
  for (const auto& s : chart.series) values.push_back(s.values);
  double y_top = 0;
  std::vector<double> yticks = nice_ticks(max_finite(values) * 1.05, 5, &y_top);
  int decimals = tick_decimals(yticks);
  double label_w = 0;
  for (double t : yticks)
    label_w = std::max(label_w, c.measure_text(format_value(t, decimals), tick).w);
  double tick_h = c.measure_text("0", tick).h;
  TextStyle axis_label = text_style(style, theme, 0.95);
  double y_label_h =
      chart.y_label.empty() ? 0 : c.measure_text(chart.y_label, axis_label).h + fs * 0.3;
  double x_label_h =
      chart.x_label.empty() ? 0 : c.measure_text(chart.x_label, axis_label).h + fs * 0.2;
  Rect plot{area.x + label_w + fs * 0.6, top + y_label_h + fs * 0.2, 0, 0};
  plot.w = area.right() - plot.x - fs * 0.4;
  plot.h = area.bottom() - plot.y - tick_h - fs * 0.4 - x_label_h;
  if (plot.w < 4 * fs || plot.h < 4 * fs)
    throw Error("plot", "'" + chart.title + "': area too small to draw");

  double x_min = *std::min_element(chart.seconds.begin(), chart.seconds.end());
  double x_max = *std::max_element(chart.seconds.begin(), chart.seconds.end());
  double pad = x_max > x_min ? (x_max - x_min) * 0.08 : 0.5;
  auto px = [&](double s) {
    return plot.x + (s - (x_min - pad)) / (x_max - x_min + 2 * pad) * plot.w;
  };
  auto py = [&](double v) { return plot.bottom() - v / y_top * plot.h; };

  // Step 2: grid, then axes over it.
  LineStyle grid{fs * 0.05, theme.grid, {}};
  LineStyle axis{fs * 0.08, theme.axis, {}};
  for (double t : yticks) {
    c.line({plot.x, py(t)}, {plot.right(), py(t)}, grid);
    TextStyle s = tick;
    s.halign = HAlign::Right;
    s.valign = VAlign::Middle;
    c.text(format_value(t, decimals), {plot.x - fs * 0.35, py(t)}, s);
  }
  for (double s : chart.seconds) {
    c.line({px(s), plot.y}, {px(s), plot.bottom()}, grid);
    c.line({px(s), plot.bottom()}, {px(s), plot.bottom() + fs * 0.25}, axis);
    TextStyle ts = tick;
    ts.halign = HAlign::Center;
    c.text(format_value(s, 1), {px(s), plot.bottom() + fs * 0.35}, ts);
  }
  c.line({plot.x, plot.y}, {plot.x, plot.bottom()}, axis);
  c.line({plot.x, plot.bottom()}, {plot.right(), plot.bottom()}, axis);
  if (!chart.y_label.empty()) c.text(chart.y_label, {area.x, top}, axis_label);
  if (!chart.x_label.empty()) {
    TextStyle s = axis_label;
    s.halign = HAlign::Center;
    s.valign = VAlign::Bottom;
    c.text(chart.x_label, {plot.x + plot.w / 2, area.bottom()}, s);
  }

  // Step 3: one curve per series through its measured steps (papers often report only 1, 2 and
  // 3 s: the line joins what exists), a marker at each.
  c.clip({plot.x - fs, plot.y - fs, plot.w + 2 * fs, plot.h + 2 * fs});
  for (size_t i = 0; i < chart.series.size(); ++i) {
    const auto& s = chart.series[i];
    LineStyle line{fs * 0.16, series_color(i), series_dashes(i, fs * 0.5)};
    std::vector<Point2> run;
    for (size_t k = 0; k < s.values.size(); ++k)
      if (std::isfinite(s.values[k])) run.push_back({px(chart.seconds[k]), py(s.values[k])});
    if (run.size() >= 2) c.polyline(run, line);
    for (size_t k = 0; k < s.values.size(); ++k)
      if (std::isfinite(s.values[k])) {
        Point2 p{px(chart.seconds[k]), py(s.values[k])};
        c.fill_circle(p, fs * 0.32, theme.background);
        c.fill_circle(p, fs * 0.24, series_color(i));
      }
  }
  c.reset_clip();

  // Step 4: the legend, top right inside the axes (curves fall with the horizon, so it is free).
  std::vector<LegendItem> items;
  for (size_t i = 0; i < chart.series.size(); ++i)
    items.push_back({series_color(i), chart.series[i].label});
  LegendStyle ls = legend_style(style, theme);
  ls.vertical = true;
  Rect box = c.measure_legend(items, ls);
  c.legend(items, {plot.right() - box.w - fs * 0.3, plot.y + fs * 0.3}, ls);
}

double class_iou_chart_height(const ClassIoUChart& chart, const PlotStyle& style) {
  const double fs = style.font_size;
  double bar_h = fs * 0.8;
  double row_h = std::max(fs * 1.3, double(chart.methods.size()) * bar_h + fs * 0.5);
  double title_h = chart.title.empty() ? 0 : fs * 1.15 * 1.2 + fs * 0.5;
  return title_h + fs * 2.2 /* legend */ + double(chart.class_ids.size()) * row_h +
         fs * 3.0 /* axis */;
}

void draw_class_iou_chart(Canvas& c, const Rect& area, const ClassIoUChart& chart,
                          const PlotStyle& style) {
  validate(chart);
  const Theme theme = theme_of(style.theme);
  const double fs = style.font_size;
  const size_t methods = chart.methods.size();

  // Step 1: title and the method legend across the top.
  double top = area.y + draw_title(c, area, chart.title, style, theme);
  std::vector<LegendItem> items;
  for (size_t m = 0; m < methods; ++m) items.push_back({series_color(m), chart.methods[m]});
  LegendStyle ls = legend_style(style, theme);
  ls.background = Color{0, 0, 0, 0};
  ls.max_width = area.w;
  Rect lbox = c.measure_legend(items, ls);
  c.legend(items, {area.x + (area.w - lbox.w) / 2, top}, ls);
  top += lbox.h + fs * 0.3;

  // Step 2: rows of classes: swatch + name on the left, one bar per method, value at its end.
  TextStyle name = text_style(style, theme, 0.9);
  name.valign = VAlign::Middle;
  TextStyle value = text_style(style, theme, 0.72);
  value.valign = VAlign::Middle;
  value.color = theme.muted;
  TextStyle tick = text_style(style, theme, 0.85);
  tick.color = theme.muted;
  tick.halign = HAlign::Center;
  double name_w = 0;
  for (int id : chart.class_ids)
    name_w = std::max(name_w, c.measure_text(pretty_class(id), name).w);
  double swatch = fs * 0.8;
  double bar_h = fs * 0.8;
  double row_h = std::max(fs * 1.3, double(methods) * bar_h + fs * 0.5);
  double value_w = c.measure_text("100.0", value).w + fs * 0.3;
  double tick_h = c.measure_text("0", tick).h;
  Rect plot{area.x + swatch + fs * 0.4 + name_w + fs * 0.6, top, 0,
            double(chart.class_ids.size()) * row_h};
  plot.w = area.right() - plot.x - value_w;
  double bottom_needed = tick_h + fs * 1.6;
  plot.h = std::min(plot.h, area.bottom() - plot.y - bottom_needed);
  if (plot.w < 4 * fs || plot.h < fs)
    throw Error("plot", "'" + chart.title + "': area too small to draw");
  row_h = plot.h / double(chart.class_ids.size());
  bar_h = std::min(bar_h, (row_h - fs * 0.4) / double(methods));

  double x_top = 0;
  std::vector<double> xticks =
      nice_ticks(std::min(100.0, std::max(1.0, max_finite(chart.iou) * 1.05)), 5, &x_top);
  auto px = [&](double v) { return plot.x + std::clamp(v, 0.0, x_top) / x_top * plot.w; };

  LineStyle grid{fs * 0.05, theme.grid, {}};
  LineStyle axis{fs * 0.08, theme.axis, {}};
  int decimals = tick_decimals(xticks);
  for (double t : xticks) {
    c.line({px(t), plot.y}, {px(t), plot.bottom()}, grid);
    c.text(format_value(t, decimals), {px(t), plot.bottom() + fs * 0.35}, tick);
  }
  for (size_t r = 0; r < chart.class_ids.size(); ++r) {
    int id = chart.class_ids[r];
    double cy = plot.y + (double(r) + 0.5) * row_h;
    // Zebra rows guide the eye from the name to the bars.
    if (r % 2 == 1)
      c.fill_rect({area.x, plot.y + double(r) * row_h, area.w, row_h},
                  theme.grid.with_alpha(0.35f));
    c.fill_rect({area.x, cy - swatch / 2, swatch, swatch},
                Color::from(class_color(id, chart.palette)), fs * 0.12);
    c.stroke_rect({area.x, cy - swatch / 2, swatch, swatch},
                  {fs * 0.04, theme.muted.with_alpha(0.6f), {}}, fs * 0.12);
    c.text(pretty_class(id), {area.x + swatch + fs * 0.4, cy}, name);
    double group_top = cy - bar_h * double(methods) / 2;
    for (size_t m = 0; m < methods; ++m) {
      double v = chart.iou[m][r];
      double y0 = group_top + double(m) * bar_h;
      Point2 label_at{plot.x + fs * 0.2, y0 + bar_h / 2};
      if (std::isfinite(v)) {
        c.fill_rect({plot.x, y0 + bar_h * 0.08, px(v) - plot.x, bar_h * 0.84}, series_color(m));
        label_at.x = px(v) + fs * 0.2;
        c.text(format_value(v, 1), label_at, value);
      } else {
        c.text("n/a", label_at, value);
      }
    }
  }
  c.line({plot.x, plot.y}, {plot.x, plot.bottom()}, axis);
  c.line({plot.x, plot.bottom()}, {plot.right(), plot.bottom()}, axis);
  TextStyle xl = text_style(style, theme, 0.95);
  xl.halign = HAlign::Center;
  c.text("IoU (%)", {plot.x + plot.w / 2, plot.bottom() + tick_h + fs * 0.6}, xl);
}

void write_horizon_chart(const std::filesystem::path& path, const HorizonChart& chart,
                         const PlotStyle& style) {
  validate(chart);
  double w = style.width_pt > 0 ? style.width_pt : 252;  // 3.5 in: one column of a two-column paper
  double h = w * 0.72;
  write_page(path, w, h, theme_of(style.theme).background, style.dpi, [&](Canvas& c) {
    double m = style.font_size * 0.6;
    draw_horizon_chart(c, {m, m, w - 2 * m, h - 2 * m}, chart, style);
  });
}

void write_class_iou_chart(const std::filesystem::path& path, const ClassIoUChart& chart,
                           const PlotStyle& style) {
  validate(chart);
  double w = style.width_pt > 0 ? style.width_pt : 252;
  double m = style.font_size * 0.6;
  double h = class_iou_chart_height(chart, style) + 2 * m;
  write_page(path, w, h, theme_of(style.theme).background, style.dpi, [&](Canvas& c) {
    draw_class_iou_chart(c, {m, m, w - 2 * m, h - 2 * m}, chart, style);
  });
}

void write_metric_plots(const std::filesystem::path& path, const MetricPlots& plots,
                        const PlotStyle& style) {
  validate(plots.miou);
  validate(plots.iou);
  bool with_classes = !plots.classes.class_ids.empty() && !plots.classes.methods.empty();
  if (with_classes) validate(plots.classes);
  const double fs = style.font_size;
  const Theme theme = theme_of(style.theme);
  double w = style.width_pt > 0 ? style.width_pt : 504;  // 7 in: the full text width
  double m = fs * 0.8;
  double title_h = plots.title.empty() ? 0 : fs * 1.4 * 1.25 + fs * 0.3;
  double subtitle_h = plots.subtitle.empty() ? 0 : fs * 1.2 + fs * 0.4;
  double chart_w = (w - 2 * m - fs * 1.5) / 2;
  double chart_h = chart_w * 0.72;
  double classes_h = with_classes ? class_iou_chart_height(plots.classes, style) + fs : 0;
  double h = m + title_h + subtitle_h + chart_h + classes_h + m;
  write_page(path, w, h, theme.background, style.dpi, [&](Canvas& c) {
    double y = m;
    if (!plots.title.empty()) {
      TextStyle t = text_style(style, theme, 1.4, true);
      t.halign = HAlign::Center;
      y += c.text(plots.title, {w / 2, y}, t).h + fs * 0.3;
    }
    if (!plots.subtitle.empty()) {
      TextStyle t = text_style(style, theme, 0.9);
      t.halign = HAlign::Center;
      t.color = theme.muted;
      c.text(plots.subtitle, {w / 2, y}, t);
      y += subtitle_h;
    }
    draw_horizon_chart(c, {m, y, chart_w, chart_h}, plots.miou, style);
    draw_horizon_chart(c, {m + chart_w + fs * 1.5, y, chart_w, chart_h}, plots.iou, style);
    y += chart_h + fs;
    if (with_classes)
      draw_class_iou_chart(c, {m, y, w - 2 * m, classes_h - fs}, plots.classes, style);
  });
}

}  // namespace occ
