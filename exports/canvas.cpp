// Canvas over Cairo. Raster canvases are CAIRO_FORMAT_ARGB32 image surfaces (premultiplied,
// native-endian 0xAARRGGBB, i.e. B,G,R,A bytes on x86), so ImageRGBA pixels are swizzled on the way
// in and out. Vector canvases write to a temporary file that finish() renames into place.
#include "exports/canvas.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include "exports/pixel_swizzle.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ {

namespace {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

void set_color(cairo_t* cr, Color c) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a);
}

inline bool all_opaque(const uint8_t* px, int count) {
  uint8_t acc = 0xFF;
  for (int n = 0; n < count; ++n) acc &= px[4 * size_t(n) + 3];
  return acc == 0xFF;
}

// Straight RGBA -> premultiplied B,G,R,A (Cairo ARGB32 on little-endian).
inline void rgba_to_cairo(const uint8_t* src, uint8_t* dst, int count) {
  if (all_opaque(src, count)) return swap_red_blue(src, dst, count);
  for (int n = 0; n < count; ++n, src += 4, dst += 4) {
    const unsigned a = src[3];
    if (a == 255) {
      dst[0] = src[2];
      dst[1] = src[1];
      dst[2] = src[0];
      dst[3] = 255;
    } else {
      dst[0] = uint8_t((src[2] * a + 127) / 255);
      dst[1] = uint8_t((src[1] * a + 127) / 255);
      dst[2] = uint8_t((src[0] * a + 127) / 255);
      dst[3] = uint8_t(a);
    }
  }
}

inline void cairo_to_rgba(const uint8_t* src, uint8_t* dst, int count) {
  if (all_opaque(src, count)) return swap_red_blue(src, dst, count);
  for (int n = 0; n < count; ++n, src += 4, dst += 4) {
    const unsigned a = src[3];
    if (a == 255) {
      dst[0] = src[2];
      dst[1] = src[1];
      dst[2] = src[0];
      dst[3] = 255;
    } else if (a == 0) {
      dst[0] = dst[1] = dst[2] = dst[3] = 0;
    } else {
      dst[0] = uint8_t(std::min(255u, (src[2] * 255 + a / 2) / a));
      dst[1] = uint8_t(std::min(255u, (src[1] * 255 + a / 2) / a));
      dst[2] = uint8_t(std::min(255u, (src[0] * 255 + a / 2) / a));
      dst[3] = uint8_t(a);
    }
  }
}

// Source-over of straight RGBA onto premultiplied BGRA, for the fast panel copy.
inline void blend_rgba_over_cairo(const uint8_t* src, uint8_t* dst, int count) {
  if (all_opaque(src, count)) return swap_red_blue(src, dst, count);
  for (int n = 0; n < count; ++n, src += 4, dst += 4) {
    const unsigned a = src[3];
    if (a == 255) {
      dst[0] = src[2];
      dst[1] = src[1];
      dst[2] = src[0];
      dst[3] = 255;
    } else if (a != 0) {
      const unsigned ia = 255 - a;
      dst[0] = uint8_t((src[2] * a + dst[0] * ia + 127) / 255);
      dst[1] = uint8_t((src[1] * a + dst[1] * ia + 127) / 255);
      dst[2] = uint8_t((src[0] * a + dst[2] * ia + 127) / 255);
      dst[3] = uint8_t((255 * a + dst[3] * ia + 127) / 255);
    }
  }
}

SurfacePtr surface_from_image(const ImageRGBA& image) {
  SurfacePtr s(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, image.width, image.height));
  if (cairo_surface_status(s.get()) != CAIRO_STATUS_SUCCESS)
    throw Error("canvas", "cannot allocate a " + std::to_string(image.width) + "x" +
                              std::to_string(image.height) + " image surface");
  cairo_surface_flush(s.get());
  uint8_t* data = cairo_image_surface_get_data(s.get());
  const int stride = cairo_image_surface_get_stride(s.get());
  for (int y = 0; y < image.height; ++y)
    rgba_to_cairo(image.at(0, y), data + size_t(y) * stride, image.width);
  cairo_surface_mark_dirty(s.get());
  return s;
}

std::string pretty_class_name(std::string_view name) {
  std::string s(name);
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

}  // namespace

std::vector<LegendItem> class_legend_items(const std::vector<int>& class_ids, Palette palette,
                                           bool pretty_names) {
  std::vector<LegendItem> items;
  items.reserve(class_ids.size());
  for (int id : class_ids) {
    std::string_view name = class_name(id);
    items.push_back({Color::from(class_color(id, palette)),
                     pretty_names ? pretty_class_name(name) : std::string(name)});
  }
  return items;
}

std::vector<int> classes_present(const std::vector<ClassHistogram>& histograms) {
  std::vector<int> ids;
  for (int c = 0; c < kNumSemanticClasses; ++c) {
    bool any = false;
    for (const ClassHistogram& h : histograms) any = any || h[c] > 0;
    if (any) ids.push_back(c);
  }
  return ids;
}

// A vector canvas's output: cairo writes through this (not to a file name of its own) so that a
// failed write keeps its errno: cairo's own status says only "error while writing to output
// stream", where the user needs "No space left on device".
struct VectorStream {
  std::FILE* f = nullptr;
  int error_number = 0;  // of the first failed write
  ~VectorStream() {
    if (f) std::fclose(f);
  }
  static cairo_status_t write(void* closure, const unsigned char* data, unsigned int length) {
    auto* s = static_cast<VectorStream*>(closure);
    if (s->error_number != 0) return CAIRO_STATUS_WRITE_ERROR;
    errno = 0;
    if (std::fwrite(data, 1, length, s->f) != length) {
      s->error_number = errno ? errno : EIO;
      return CAIRO_STATUS_WRITE_ERROR;
    }
    return CAIRO_STATUS_SUCCESS;
  }
  // Closes the file; the errno of the first failure, or 0.
  int close() {
    if (f && std::fclose(f) != 0 && error_number == 0) error_number = errno ? errno : EIO;
    f = nullptr;
    return error_number;
  }
};

struct Canvas::Impl {
  std::optional<AtomicFile> file;  // vector canvases; declared first so it outlives the surface
  VectorStream stream;             // the temporary file the surface writes to
  SurfacePtr surface;
  ContextPtr cr;
  double width = 0, height = 0;  // user units
  double scale = 1;
  bool vector = false;
  bool clipped = false;
  bool finished = false;

  // The drawing context; drawing on a finished vector canvas is an error, not a crash.
  cairo_t* ctx() const {
    if (!cr) throw Error(file ? file->destination().string() : "canvas", "drawing after finish()");
    return cr.get();
  }

  void init_context() {
    cr.reset(cairo_create(surface.get()));
    if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
      throw Error("canvas", std::string("cannot create a drawing context: ") +
                                cairo_status_to_string(cairo_status(cr.get())));
    cairo_scale(cr.get(), scale, scale);
    // Unhinted metrics: text lays out identically on raster and vector canvases.
    cairo_font_options_t* options = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(options, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(options, CAIRO_HINT_STYLE_SLIGHT);
    cairo_font_options_set_antialias(options, CAIRO_ANTIALIAS_GRAY);
    cairo_set_font_options(cr.get(), options);
    cairo_font_options_destroy(options);
  }

  void select_font(const TextStyle& style) const {
    cairo_select_font_face(ctx(), style.monospace ? "DejaVu Sans Mono" : "DejaVu Sans",
                           style.italic ? CAIRO_FONT_SLANT_ITALIC : CAIRO_FONT_SLANT_NORMAL,
                           style.bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(ctx(), style.size);
  }

  // Lays out one line: returns its box and the baseline origin for the anchor and alignment.
  Rect layout_text(std::string_view text, Point2 anchor, const TextStyle& style,
                   Point2* origin) const {
    cairo_save(ctx());
    select_font(style);
    cairo_font_extents_t fe;
    cairo_font_extents(ctx(), &fe);
    cairo_text_extents_t te;
    const std::string s(text);
    cairo_text_extents(ctx(), s.c_str(), &te);
    cairo_restore(ctx());

    const double w = te.x_advance;
    double x = anchor.x;
    if (style.halign == HAlign::Center) x -= w / 2;
    if (style.halign == HAlign::Right) x -= w;
    double baseline = anchor.y;
    switch (style.valign) {
      case VAlign::Top:
        baseline = anchor.y + fe.ascent;
        break;
      case VAlign::Middle:
        baseline = anchor.y + (fe.ascent - fe.descent) / 2;
        break;
      case VAlign::Baseline:
        break;
      case VAlign::Bottom:
        baseline = anchor.y - fe.descent;
        break;
    }
    if (origin) *origin = {x, baseline};
    return {x, baseline - fe.ascent, w, fe.ascent + fe.descent};
  }

  void rect_path(const Rect& r, double radius) const {
    cairo_t* c = ctx();
    radius = std::min({radius, r.w / 2, r.h / 2});
    if (radius <= 0) {
      cairo_rectangle(c, r.x, r.y, r.w, r.h);
      return;
    }
    const double pi = M_PI;
    cairo_new_sub_path(c);
    cairo_arc(c, r.x + r.w - radius, r.y + radius, radius, -pi / 2, 0);
    cairo_arc(c, r.x + r.w - radius, r.y + r.h - radius, radius, 0, pi / 2);
    cairo_arc(c, r.x + radius, r.y + r.h - radius, radius, pi / 2, pi);
    cairo_arc(c, r.x + radius, r.y + radius, radius, pi, 3 * pi / 2);
    cairo_close_path(c);
  }

  void apply_line(const LineStyle& style) const {
    cairo_t* c = ctx();
    set_color(c, style.color);
    cairo_set_line_width(c, style.width);
    cairo_set_line_cap(c, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(c, CAIRO_LINE_JOIN_ROUND);
    cairo_set_dash(c, style.dashes.empty() ? nullptr : style.dashes.data(),
                   int(style.dashes.size()), 0);
  }

  struct LegendLayout {
    Rect box;
    std::vector<Point2> item_origin;  // top-left of each swatch, relative to the box's top-left
    double row_h = 0;
  };

  LegendLayout layout_legend(const std::vector<LegendItem>& items, const LegendStyle& style) const {
    TextStyle ts;
    ts.size = style.font_size;
    LegendLayout out;
    const double text_h = measure(" ", ts).h;
    out.row_h = std::max(style.swatch, text_h);
    const double limit = style.max_width > 0 ? style.max_width - 2 * style.padding : 1e30;
    double x = 0, y = 0, widest = 0;
    for (size_t n = 0; n < items.size(); ++n) {
      const double swatch_w = items[n].line ? 2 * style.swatch : style.swatch;
      const double item_w = swatch_w + style.gap + measure(items[n].label, ts).w;
      const bool new_row = n > 0 && (style.vertical || x + style.item_spacing + item_w > limit);
      if (new_row) {
        x = 0;
        y += out.row_h + style.row_spacing;
      } else if (n > 0) {
        x += style.item_spacing;
      }
      out.item_origin.push_back({style.padding + x, style.padding + y});
      x += item_w;
      widest = std::max(widest, x);
    }
    const double rows_h = items.empty() ? 0 : y + out.row_h;
    out.box = {0, 0, widest + 2 * style.padding, rows_h + 2 * style.padding};
    return out;
  }

  Rect measure(std::string_view text, const TextStyle& style) const {
    TextStyle s = style;
    s.halign = HAlign::Left;
    s.valign = VAlign::Top;
    return layout_text(text, {0, 0}, s, nullptr);
  }
};

Canvas::Canvas(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Canvas::Canvas(Canvas&&) noexcept = default;
Canvas& Canvas::operator=(Canvas&&) noexcept = default;
Canvas::~Canvas() = default;

Canvas Canvas::raster(int width_px, int height_px, Color background, double scale) {
  if (width_px <= 0 || height_px <= 0 || scale <= 0)
    throw Error("canvas", "invalid raster size " + std::to_string(width_px) + "x" +
                              std::to_string(height_px));
  auto impl = std::make_unique<Impl>();
  impl->surface.reset(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width_px, height_px));
  if (cairo_surface_status(impl->surface.get()) != CAIRO_STATUS_SUCCESS)
    throw Error("canvas", "cannot allocate a " + std::to_string(width_px) + "x" +
                              std::to_string(height_px) + " raster");
  impl->scale = scale;
  impl->width = width_px / scale;
  impl->height = height_px / scale;
  impl->init_context();
  cairo_save(impl->cr.get());
  cairo_set_operator(impl->cr.get(), CAIRO_OPERATOR_SOURCE);
  set_color(impl->cr.get(), background);
  cairo_paint(impl->cr.get());
  cairo_restore(impl->cr.get());
  return Canvas(std::move(impl));
}

Canvas Canvas::raster(const ImageRGBA& image) {
  if (image.empty()) throw Error("canvas", "cannot draw on an empty image");
  auto impl = std::make_unique<Impl>();
  impl->surface = surface_from_image(image);
  impl->width = image.width;
  impl->height = image.height;
  impl->init_context();
  return Canvas(std::move(impl));
}

Canvas Canvas::make_vector(const std::filesystem::path& path, double w, double h, bool pdf) {
  if (!(w > 0 && h > 0)) throw Error(path.string(), "invalid page size");
  auto impl = std::make_unique<Impl>();
  impl->file.emplace(path);
  const std::string temp = impl->file->temp_path().string();
  impl->stream.f = std::fopen(temp.c_str(), "wb");
  if (!impl->stream.f)
    throw Error(path.string(), std::string("cannot open for writing: ") + std::strerror(errno));
  VectorStream* stream = &impl->stream;
  impl->surface.reset(
      pdf ? cairo_pdf_surface_create_for_stream(&VectorStream::write, stream, w, h)
          : cairo_svg_surface_create_for_stream(&VectorStream::write, stream, w, h));
  const cairo_status_t status = cairo_surface_status(impl->surface.get());
  if (status != CAIRO_STATUS_SUCCESS)
    throw Error(path.string(), std::string("cannot create: ") + cairo_status_to_string(status));
  if (!pdf) cairo_svg_surface_set_document_unit(impl->surface.get(), CAIRO_SVG_UNIT_PT);
  impl->vector = true;
  impl->width = w;
  impl->height = h;
  impl->init_context();
  return Canvas(std::move(impl));
}

Canvas Canvas::pdf(const std::filesystem::path& path, double width_pt, double height_pt) {
  return make_vector(path, width_pt, height_pt, true);
}
Canvas Canvas::svg(const std::filesystem::path& path, double width_pt, double height_pt) {
  return make_vector(path, width_pt, height_pt, false);
}

double Canvas::width() const {
  return impl_->width;
}
double Canvas::height() const {
  return impl_->height;
}
bool Canvas::is_vector() const {
  return impl_->vector;
}

void Canvas::fill_rect(const Rect& r, Color fill, double radius) {
  cairo_t* c = impl_->ctx();
  cairo_new_path(c);
  impl_->rect_path(r, radius);
  set_color(c, fill);
  cairo_fill(c);
}

void Canvas::stroke_rect(const Rect& r, const LineStyle& line, double radius) {
  cairo_t* c = impl_->ctx();
  cairo_new_path(c);
  impl_->rect_path(r, radius);
  impl_->apply_line(line);
  cairo_stroke(c);
}

void Canvas::line(Point2 a, Point2 b, const LineStyle& style) {
  polyline({a, b}, style, false);
}

void Canvas::polyline(const std::vector<Point2>& points, const LineStyle& style, bool closed) {
  if (points.size() < 2) return;
  cairo_t* c = impl_->ctx();
  cairo_new_path(c);
  cairo_move_to(c, points[0].x, points[0].y);
  for (size_t n = 1; n < points.size(); ++n) cairo_line_to(c, points[n].x, points[n].y);
  if (closed) cairo_close_path(c);
  impl_->apply_line(style);
  cairo_stroke(c);
}

void Canvas::fill_circle(Point2 centre, double radius, Color fill) {
  cairo_t* c = impl_->ctx();
  cairo_new_path(c);
  cairo_arc(c, centre.x, centre.y, radius, 0, 2 * M_PI);
  set_color(c, fill);
  cairo_fill(c);
}

void Canvas::image(const ImageRGBA& img, const Rect& dst, bool smooth) {
  if (img.empty() || dst.w <= 0 || dst.h <= 0) return;
  cairo_t* c = impl_->ctx();
  const bool unscaled = dst.w == img.width && dst.h == img.height;
  const bool integral = dst.x == std::floor(dst.x) && dst.y == std::floor(dst.y);
  if (!impl_->vector && impl_->scale == 1 && !impl_->clipped && unscaled && integral) {
    // Fast path: a clipped row-by-row copy straight into the surface, no resampling.
    cairo_surface_t* s = impl_->surface.get();
    cairo_surface_flush(s);
    uint8_t* data = cairo_image_surface_get_data(s);
    const int stride = cairo_image_surface_get_stride(s);
    const int sw = cairo_image_surface_get_width(s), sh = cairo_image_surface_get_height(s);
    const int x0 = int(dst.x), y0 = int(dst.y);
    const int cx0 = std::max(0, x0), cx1 = std::min(sw, x0 + img.width);
    const int cy0 = std::max(0, y0), cy1 = std::min(sh, y0 + img.height);
    for (int y = cy0; y < cy1; ++y)
      if (cx1 > cx0)
        blend_rgba_over_cairo(img.at(cx0 - x0, y - y0), data + size_t(y) * stride + size_t(cx0) * 4,
                              cx1 - cx0);
    cairo_surface_mark_dirty(s);
    return;
  }
  SurfacePtr src = surface_from_image(img);
  cairo_save(c);
  cairo_new_path(c);
  cairo_rectangle(c, dst.x, dst.y, dst.w, dst.h);
  cairo_clip(c);
  cairo_translate(c, dst.x, dst.y);
  cairo_scale(c, dst.w / img.width, dst.h / img.height);
  cairo_set_source_surface(c, src.get(), 0, 0);
  cairo_pattern_set_filter(cairo_get_source(c), smooth ? CAIRO_FILTER_GOOD : CAIRO_FILTER_NEAREST);
  cairo_pattern_set_extend(cairo_get_source(c), CAIRO_EXTEND_PAD);
  cairo_paint(c);
  cairo_restore(c);
}

Rect Canvas::text(std::string_view text, Point2 anchor, const TextStyle& style) {
  Point2 origin;
  const Rect box = impl_->layout_text(text, anchor, style, &origin);
  if (text.empty()) return box;
  cairo_t* c = impl_->ctx();
  cairo_save(c);
  impl_->select_font(style);
  set_color(c, style.color);
  cairo_move_to(c, origin.x, origin.y);
  const std::string s(text);
  cairo_show_text(c, s.c_str());
  cairo_restore(c);
  return box;
}

Rect Canvas::measure_text(std::string_view text, const TextStyle& style) const {
  return impl_->measure(text, style);
}

Rect Canvas::measure_legend(const std::vector<LegendItem>& items, const LegendStyle& style) const {
  return impl_->layout_legend(items, style).box;
}

Rect Canvas::legend(const std::vector<LegendItem>& items, Point2 top_left,
                    const LegendStyle& style) {
  Impl::LegendLayout layout = impl_->layout_legend(items, style);
  Rect box = layout.box;
  box.x = top_left.x;
  box.y = top_left.y;
  if (items.empty()) return box;
  if (style.background.a > 0) fill_rect(box, style.background, style.corner_radius);
  TextStyle ts;
  ts.size = style.font_size;
  ts.color = style.text;
  ts.valign = VAlign::Middle;
  for (size_t n = 0; n < items.size(); ++n) {
    const double x = box.x + layout.item_origin[n].x;
    const double row_top = box.y + layout.item_origin[n].y;
    const double mid = row_top + layout.row_h / 2;
    const double sw_w = items[n].line ? 2 * style.swatch : style.swatch;
    if (items[n].line) {
      LineStyle stroke{style.swatch * 0.3, items[n].color, {}};
      if (items[n].dashed) stroke.dashes = {style.swatch * 0.45, style.swatch * 0.45};
      line({x + stroke.width / 2, mid}, {x + sw_w - stroke.width / 2, mid}, stroke);
    } else {
      const Rect sw{x, mid - style.swatch / 2, style.swatch, style.swatch};
      fill_rect(sw, items[n].color, style.swatch * 0.18);
      if (style.swatch_border.a > 0)
        stroke_rect(sw, LineStyle{0.75, style.swatch_border, {}}, style.swatch * 0.18);
    }
    text(items[n].label, {x + sw_w + style.gap, mid}, ts);
  }
  return box;
}

void Canvas::panel_title(const Rect& panel, std::string_view title, double band_h,
                         const TextStyle& style, Color band) {
  if (band.a > 0) fill_rect({panel.x, panel.y, panel.w, band_h}, band);
  TextStyle ts = style;
  ts.halign = HAlign::Center;
  ts.valign = VAlign::Middle;
  text(title, {panel.x + panel.w / 2, panel.y + band_h / 2}, ts);
}

void Canvas::clip(const Rect& r) {
  cairo_t* c = impl_->ctx();
  cairo_reset_clip(c);
  cairo_new_path(c);
  cairo_rectangle(c, r.x, r.y, r.w, r.h);
  cairo_clip(c);
  impl_->clipped = true;
}

void Canvas::reset_clip() {
  cairo_reset_clip(impl_->ctx());
  impl_->clipped = false;
}

ImageRGBA Canvas::to_image() const {
  ImageRGBA out;
  to_image(out);
  return out;
}

const uint8_t* Canvas::raster_pixels(int* stride) const {
  if (impl_->vector) throw Error("canvas", "raster_pixels() needs a raster canvas");
  cairo_surface_t* s = impl_->surface.get();
  cairo_surface_flush(s);
  *stride = cairo_image_surface_get_stride(s);
  return cairo_image_surface_get_data(s);
}

void Canvas::to_image(ImageRGBA& out) const {
  if (impl_->vector) throw Error("canvas", "to_image() needs a raster canvas");
  cairo_surface_t* s = impl_->surface.get();
  cairo_surface_flush(s);
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  if (out.width != w || out.height != h) out = ImageRGBA(w, h);
  const uint8_t* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  for (int y = 0; y < h; ++y) cairo_to_rgba(data + size_t(y) * stride, out.at(0, y), w);
}

void Canvas::finish() {
  if (!impl_->vector || impl_->finished) return;
  const std::string where = impl_->file->destination().string();
  impl_->cr.reset();
  cairo_surface_finish(impl_->surface.get());
  const cairo_status_t status = cairo_surface_status(impl_->surface.get());
  impl_->surface.reset();
  if (const int error_number = impl_->stream.close())
    throw Error(where, std::string("write failed: ") + std::strerror(error_number));
  if (status != CAIRO_STATUS_SUCCESS)
    throw Error(where, std::string("cannot write: ") + cairo_status_to_string(status));
  impl_->file->commit();
  impl_->finished = true;
}

}  // namespace occ
