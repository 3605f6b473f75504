// The texts over panels, from what make_panel() found: number formats shared by every layout,
// and the captions of occ video's panels and occ figure's cells.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "scenes/scene.h"
#include "views/panel.h"

namespace occ::views {

std::string fixed(double v, int decimals);  // "%.*f"
std::string signed_seconds(double t);       // "+1.5 s", "-0.5 s", "0.0 s"
std::string compact_count(uint64_t n);      // 950, 1.2k, 12k
// Numbers on generated command lines: digits enough to parse back to the same value.
std::string exact(float v);   // "%.9g"
std::string exact(double v);  // "%.17g"

// How far the ego is from the origin at waypoint `index` (0-based) of `path`; nullopt when it
// is missing or invalid.
std::optional<double> waypoint_distance(const Trajectory& path, int index);

// occ video, a panel showing a forecast step: "mIoU 31.2  IoU 52.8", for a diff
// "wrong 1.2k  FP 950  FN 12k".
std::string video_step_caption(PanelKind kind, const PanelView& view);

// occ figure, one cell: truth "ego 12.3 m"; forecast "mIoU 31.2 · ego 11.9 m"; diff
// "mIoU 31.2 · 12.3k wrong". `ego` is the ego's distance at the step shown (the truth's for the
// truth row, the prediction's for a forecast row).
std::string figure_caption(PanelKind kind, const PanelView& view, std::optional<double> ego);

}  // namespace occ::views
