#include "exports/video_compositor.h"

#include <algorithm>
#include <cmath>

#include "scenes/error.h"

namespace occ {

namespace {

// A dark frame around the renders: the sky-lit panels stand out and white text stays readable.
const Color kChrome = Color::hex(0x14161bff);
const Color kText = Color::hex(0xf3f4f6ff);
const Color kMuted = Color::hex(0xa1a7b3ff);
const Color kHistory = Color::hex(0x4c8df6ff);
const Color kNow = Color::hex(0xe5e7ebff);
const Color kFuture = Color::hex(0xf5a524ff);
const Color kPlaceholder = Color::hex(0x262a33ff);

Color phase_color(VideoPhase p) {
  switch (p) {
    case VideoPhase::History:
      return kHistory;
    case VideoPhase::Now:
      return kNow;
    case VideoPhase::Future:
      return kFuture;
    case VideoPhase::None:
      break;
  }
  return kMuted;
}

const char* phase_word(VideoPhase p) {
  switch (p) {
    case VideoPhase::History:
      return "HISTORY";
    case VideoPhase::Now:
      return "NOW";
    case VideoPhase::Future:
      return "FUTURE";
    case VideoPhase::None:
      break;
  }
  return "";
}

}  // namespace

std::string VideoCompositor::elide(const std::string& text, const TextStyle& style,
                                   double max_w) const {
  if (canvas_.measure_text(text, style).w <= max_w) return text;
  // Drop whole UTF-8 characters from the end until "text..." fits.
  std::string t = text;
  while (!t.empty()) {
    while (!t.empty() && (static_cast<unsigned char>(t.back()) & 0xC0) == 0x80) t.pop_back();
    if (!t.empty()) t.pop_back();  // the character's lead (or ASCII) byte
    if (canvas_.measure_text(t + "\u2026", style).w <= max_w) return t + "\u2026";
  }
  return "";
}

VideoCompositor::VideoCompositor(int width, int height, int panel_count,
                                 PanelArrangement arrangement, std::vector<LegendItem> legend)
    : width_(width),
      height_(height),
      // Text scales with the frame; wide-but-short and narrow frames scale by their tighter side.
      s_(std::clamp(std::min(height / 1080.0, width / 1280.0), 0.3, 4.0)),
      legend_(std::move(legend)),
      canvas_(Canvas::raster(std::max(width, 1), std::max(height, 1), kChrome)) {
  if (panel_count < 1) throw Error("video layout", "needs at least one panel");

  header_h_ = int(std::lround(76 * s_));
  legend_style_.font_size = 17 * s_;
  legend_style_.swatch = 16 * s_;
  legend_style_.gap = 7 * s_;
  legend_style_.item_spacing = 20 * s_;
  legend_style_.row_spacing = 6 * s_;
  legend_style_.padding = 10 * s_;
  legend_style_.text = kText;
  legend_style_.background = Color{0, 0, 0, 0};
  legend_style_.swatch_border = Color{1, 1, 1, 0.35f};
  legend_style_.max_width = width - 24 * s_;
  footer_h_ = legend_.empty() ? int(std::lround(12 * s_))
                              : int(std::ceil(canvas_.measure_legend(legend_, legend_style_).h));

  // Panels fill the area between header and footer, separated by thin gutters.
  const int gutter = std::max(2, int(std::lround(4 * s_)));
  int cols = panel_count, rows = 1;
  if (arrangement == PanelArrangement::Grid && panel_count > 3) {
    cols = int(std::ceil(std::sqrt(double(panel_count))));
    rows = (panel_count + cols - 1) / cols;
  }
  const int area_y = header_h_, area_h = height - header_h_ - footer_h_;
  const int pw = (width - gutter * (cols + 1)) / cols;
  const int ph = (area_h - gutter * (rows - 1)) / rows;
  if (pw < 16 || ph < 16)
    throw Error("video layout", std::to_string(width) + "x" + std::to_string(height) +
                                    " is too small for " + std::to_string(panel_count) + " panels");
  // Centre the block of panels (integer sizes leave a few pixels over).
  const int used_w = cols * pw + (cols - 1) * gutter, used_h = rows * ph + (rows - 1) * gutter;
  const int x0 = (width - used_w) / 2, y0 = area_y + (area_h - used_h) / 2;
  for (int i = 0; i < panel_count; ++i) {
    const int c = i % cols, r = i / cols;
    panels_.push_back({x0 + c * (pw + gutter), y0 + r * (ph + gutter), pw, ph});
  }
}

void VideoCompositor::compose(const std::vector<const ImageRGBA*>& images,
                              const std::vector<PanelOverlay>& overlays, const FrameOverlay& frame,
                              ImageRGBA& out) {
  compose(images, overlays, frame);
  canvas_.to_image(out);
}

FrameBgra VideoCompositor::compose(const std::vector<const ImageRGBA*>& images,
                                   const std::vector<PanelOverlay>& overlays,
                                   const FrameOverlay& frame) {
  canvas_.fill_rect({0, 0, double(width_), double(height_)}, kChrome);
  for (size_t i = 0; i < panels_.size(); ++i) {
    const PanelRect& r = panels_[i];
    const ImageRGBA* img = i < images.size() ? images[i] : nullptr;
    if (img && img->width == r.w && img->height == r.h) {
      canvas_.image(*img, {double(r.x), double(r.y), double(r.w), double(r.h)});
    } else if (img) {
      canvas_.image(*img, {double(r.x), double(r.y), double(r.w), double(r.h)}, true);
    } else {
      canvas_.fill_rect({double(r.x), double(r.y), double(r.w), double(r.h)}, kPlaceholder);
    }
    draw_panel_overlay(r, i < overlays.size() ? overlays[i] : PanelOverlay{}, img != nullptr);
  }
  draw_header(frame);
  if (!legend_.empty()) {
    const Rect box = canvas_.measure_legend(legend_, legend_style_);
    canvas_.legend(legend_, {(width_ - box.w) / 2, double(height_ - footer_h_)}, legend_style_);
  }
  FrameBgra out;
  out.width = width_;
  out.height = height_;
  out.pixels = canvas_.raster_pixels(&out.stride);
  return out;
}

void VideoCompositor::draw_header(const FrameOverlay& f) {
  const double s = s_, h = header_h_, margin = 22 * s;
  const double timeline_h = f.timeline_steps > 0 ? 8 * s : 0;
  const double mid = (h - timeline_h) / 2;

  TextStyle heading;
  heading.size = 24 * s;
  heading.bold = true;
  heading.color = kText;
  heading.valign = VAlign::Bottom;
  TextStyle sub;
  sub.size = 16 * s;
  sub.color = kMuted;

  // Time stamp and phase pill, centred as one group.
  TextStyle time;
  time.size = 32 * s;
  time.bold = true;
  time.monospace = true;  // digits keep their place from frame to frame
  time.color = kText;
  time.valign = VAlign::Middle;
  TextStyle pill_text;
  pill_text.size = 15 * s;
  pill_text.bold = true;
  pill_text.color = Color::hex(0x111111ff);
  pill_text.valign = VAlign::Middle;
  pill_text.halign = HAlign::Center;
  const Rect t = canvas_.measure_text(f.time_label, time);
  const bool pill = f.phase != VideoPhase::None;
  const Rect pt = canvas_.measure_text(phase_word(f.phase), pill_text);
  const double pill_w = pill ? pt.w + 20 * s : 0, pill_h = 26 * s, gap = pill ? 14 * s : 0;
  const double group_w = t.w + gap + pill_w;
  const double group_x = (width_ - group_w) / 2;
  // Side texts only where they clear the centre group (small frames drop them, right first).
  const double left_room = group_x - margin - 16 * s;
  const double right_room = width_ - margin - (group_x + group_w) - 16 * s;
  const std::string head = elide(f.heading, heading, left_room);
  canvas_.text(head, {margin, mid + 2 * s}, heading);
  if (canvas_.measure_text(f.subheading, sub).w <= left_room)
    canvas_.text(f.subheading, {margin, mid + 4 * s}, sub);
  canvas_.text(f.time_label, {group_x, mid}, time);
  if (pill) {
    const Rect pr{group_x + t.w + gap, mid - pill_h / 2, pill_w, pill_h};
    canvas_.fill_rect(pr, phase_color(f.phase), pill_h / 2);
    canvas_.text(phase_word(f.phase), {pr.x + pr.w / 2, mid}, pill_text);
  }

  // Right-hand text, one or two lines.
  TextStyle right = sub;
  right.halign = HAlign::Right;
  const size_t nl = f.right_text.find('\n');
  double right_w = 0;
  for (const std::string& line :
       {f.right_text.substr(0, nl),
        nl == std::string::npos ? std::string() : f.right_text.substr(nl + 1)})
    right_w = std::max(right_w, canvas_.measure_text(line, right).w);
  if (right_w > right_room) {
    // no room: leave it out
  } else if (nl == std::string::npos) {
    right.valign = VAlign::Middle;
    canvas_.text(f.right_text, {width_ - margin, mid}, right);
  } else {
    right.valign = VAlign::Bottom;
    canvas_.text(f.right_text.substr(0, nl), {width_ - margin, mid}, right);
    right.valign = VAlign::Top;
    canvas_.text(f.right_text.substr(nl + 1), {width_ - margin, mid + 2 * s}, right);
  }

  // Timeline: one cell per step, history in blue, future in amber, the current one bright.
  if (f.timeline_steps > 0) {
    const double y = h - timeline_h - 2 * s, cell_gap = 3 * s;
    const double cell_w =
        (width_ - 2 * margin - cell_gap * (f.timeline_steps - 1)) / f.timeline_steps;
    for (int i = 0; i < f.timeline_steps; ++i) {
      const Color base = i < f.timeline_history ? kHistory : kFuture;
      const bool current = i == f.timeline_current;
      const bool past = i < f.timeline_current;
      const Color c = base.with_alpha(current ? 1.f : past ? 0.55f : 0.22f);
      canvas_.fill_rect({margin + i * (cell_w + cell_gap), y + (current ? 0 : 1.5 * s), cell_w,
                         current ? timeline_h : timeline_h - 3 * s},
                        c, 2 * s);
    }
  }
}

void VideoCompositor::draw_panel_overlay(const PanelRect& pr, const PanelOverlay& o,
                                         bool has_image) {
  const double s = s_;
  const Rect r{double(pr.x), double(pr.y), double(pr.w), double(pr.h)};
  if (!has_image && !o.placeholder.empty()) {
    TextStyle ts;
    ts.size = 22 * s;
    ts.color = kMuted;
    ts.halign = HAlign::Center;
    ts.valign = VAlign::Middle;
    canvas_.text(o.placeholder, {r.x + r.w / 2, r.y + r.h / 2}, ts);
  }
  if (!o.title.empty()) {
    TextStyle ts;
    ts.size = 21 * s;
    ts.bold = true;
    ts.color = kText;
    canvas_.panel_title(r, elide(o.title, ts, r.w - 16 * s), 40 * s, ts,
                        Color{0.03f, 0.035f, 0.05f, 0.62f});
  }
  TextStyle cap;
  cap.size = 18 * s;
  cap.monospace = true;
  cap.color = kText;
  cap.valign = VAlign::Middle;
  const double pad = 9 * s, box_h = 34 * s, inset = 12 * s;
  TextStyle note = cap;
  note.monospace = false;
  note.size = 16 * s;
  const double cap_w = o.caption.empty() ? 0 : canvas_.measure_text(o.caption, cap).w + 2 * pad;
  const double note_w = o.note.empty() ? 0 : canvas_.measure_text(o.note, note).w + 2 * pad;
  const bool show_note = !o.note.empty() && cap_w + note_w + 3 * inset <= r.w;
  if (!o.caption.empty() && cap_w + 2 * inset <= r.w) {
    const Rect m = canvas_.measure_text(o.caption, cap);
    const Rect box{r.x + inset, r.bottom() - inset - box_h, m.w + 2 * pad, box_h};
    canvas_.fill_rect(box, Color{0.03f, 0.035f, 0.05f, 0.66f}, 6 * s);
    canvas_.text(o.caption, {box.x + pad, box.y + box_h / 2}, cap);
  }
  if (show_note) {
    const Rect m = canvas_.measure_text(o.note, note);
    const Rect box{r.right() - inset - m.w - 2 * pad, r.bottom() - inset - box_h, m.w + 2 * pad,
                   box_h};
    canvas_.fill_rect(box, Color{0.03f, 0.035f, 0.05f, 0.66f}, 6 * s);
    canvas_.text(o.note, {box.x + pad, box.y + box_h / 2}, note);
  }
}

}  // namespace occ
