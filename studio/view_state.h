// One connection's view of the data: scene, frame, horizon, playback, the shared camera, class
// visibility and diff options. Pure state and rules (no ImGui), so tests check them directly.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "analysis/occupancy_metrics.h"
#include "render/render_scene.h"
#include "scenes/classes.h"
#include "studio/camera_control.h"
#include "views/panel.h"

namespace occ::studio {

class StudioData;

using PanelKind = views::PanelKind;  // one "what a panel shows" (views/panel.h)

struct PanelSpec {
  PanelKind kind = PanelKind::Truth;
  int forecaster = -1;  // Forecast, Diff: index into StudioData::forecasts()
  std::string title;    // "ground truth", "copy (+1.5 s)", "diff: copy"
};

enum class SceneSort { Order, Name, Split, Frames, MIoU, IoU };

// Keyframes are 2 Hz: playback at speed 1 advances one frame every 0.5 s.
constexpr double kPlaybackFramesPerSecond = 2.0;

struct ViewState {
  int scene = 0;
  int frame = 0;
  int horizon = 1;  // forecast step shown, 1..StudioData::horizon() (1 = 0.5 s ahead)
  bool playing = false;
  float speed = 1.0f;         // playback multiplier (1, 2, 4)
  double playback_clock = 0;  // seconds since the last frame advance
  ViewCamera camera;
  std::array<bool, kNumClasses> visible{};  // per class 0..16 (17 = free, unused)
  bool show_diff = true;
  DiffMode diff_mode = DiffMode::All;
  bool shadows = true;
  bool trajectory = true;
  MetricConvention convention = MetricConvention::OccWorld;
  // The scene table's order: a column (the dataset's order when Order), ascending or not. The
  // scores are the first forecast's at the horizon; scenes not scored yet always go last.
  SceneSort scene_sort = SceneSort::Order;
  bool sort_descending = false;

  ViewState();
  // Every class visible?
  bool all_visible() const;
};

// The panels shown, left to right: ground truth, each forecast, the first forecast's diff.
std::vector<PanelSpec> panels_for(const ViewState& state, const StudioData& data);

// Selects a scene: the frame goes to the first one with a forecast at the current horizon (the
// horizon itself; 0 without forecasts), playback stops.
void select_scene(ViewState& state, StudioData& data, int scene);
// Clamps and sets the frame (the timeline, arrow keys).
void set_frame(ViewState& state, const StudioData& data, int frame);
// Advances playback by dt seconds; wraps at the end of the scene. True when the frame changed.
bool advance_playback(ViewState& state, const StudioData& data, double dt);
// Seconds until the next playback frame (infinity when paused).
double seconds_to_next_frame(const ViewState& state);
int frame_count(const ViewState& state, const StudioData& data);

}  // namespace occ::studio
