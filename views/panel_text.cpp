#include "views/panel_text.h"

#include <cmath>
#include <cstdio>

namespace occ::views {

std::string fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string signed_seconds(double t) {
  if (std::abs(t) < 0.05) return "0.0 s";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f s", t);
  return buf;
}

std::string exact(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", double(v));
  return buf;
}

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string compact_count(uint64_t n) {
  if (n >= 10000) return fixed(n / 1000.0, 0) + "k";
  if (n >= 1000) return fixed(n / 1000.0, 1) + "k";
  return std::to_string(n);
}

std::optional<double> waypoint_distance(const Trajectory& path, int index) {
  if (index < 0 || size_t(index) >= path.points.size()) return std::nullopt;
  if (size_t(index) < path.valid.size() && !path.valid[size_t(index)]) return std::nullopt;
  return path.points[size_t(index)].norm();
}

std::string video_step_caption(PanelKind kind, const PanelView& view) {
  if (kind == PanelKind::Diff)
    return "wrong " + compact_count(view.diff.wrong) + "  FP " +
           compact_count(view.diff.false_positive) + "  FN " +
           compact_count(view.diff.false_negative);
  if (!view.scores) return {};
  return "mIoU " + fixed(100 * view.scores->miou, 1) + "  IoU " + fixed(100 * view.scores->iou, 1);
}

std::string figure_caption(PanelKind kind, const PanelView& view, std::optional<double> ego) {
  if (kind == PanelKind::Truth) return ego ? "ego " + fixed(*ego, 1) + " m" : std::string();
  const std::string miou = view.scores ? "mIoU " + fixed(100.0 * view.scores->miou, 1) : "";
  if (kind == PanelKind::Forecast) return ego ? miou + " · ego " + fixed(*ego, 1) + " m" : miou;
  // Figures count errors to one decimal in thousands (12.3k), finer than the video's 12k.
  const uint64_t errors = view.diff.total();
  return miou + " · " +
         (errors >= 1000 ? fixed(errors / 1000.0, 1) + "k" : std::to_string(errors)) + " wrong";
}

}  // namespace occ::views
