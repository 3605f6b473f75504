#include "studio/view_state.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "studio/studio_data.h"

namespace occ::studio {

ViewState::ViewState() {
  visible.fill(true);
}

bool ViewState::all_visible() const {
  for (int c = 0; c < kNumSemanticClasses; ++c)
    if (!visible[size_t(c)]) return false;
  return true;
}

std::vector<PanelSpec> panels_for(const ViewState& state, const StudioData& data) {
  std::vector<PanelSpec> panels;
  panels.push_back(PanelSpec{PanelKind::Truth, -1, "ground truth"});
  if (data.single_file()) return panels;
  char ahead[32];
  std::snprintf(ahead, sizeof ahead, " (+%.1f s)", state.horizon * 0.5);
  for (size_t f = 0; f < data.forecasts().size(); ++f)
    panels.push_back(PanelSpec{PanelKind::Forecast, int(f), data.forecasts()[f].label + ahead});
  if (state.show_diff && !data.forecasts().empty())
    panels.push_back(PanelSpec{PanelKind::Diff, 0, "diff: " + data.forecasts()[0].label});
  return panels;
}

int frame_count(const ViewState& state, const StudioData& data) {
  return int(data.dataset().scenes[size_t(state.scene)].frames.size());
}

void set_frame(ViewState& state, const StudioData& data, int frame) {
  state.frame = std::clamp(frame, 0, frame_count(state, data) - 1);
}

void select_scene(ViewState& state, StudioData& data, int scene) {
  state.scene = std::clamp(scene, 0, int(data.dataset().scenes.size()) - 1);
  state.playing = false;
  state.playback_clock = 0;
  set_frame(state, data, data.horizon() > 0 ? state.horizon : 0);
  // Forecasts often start later (they need observed history): go to the first one.
  if (data.forecasts().empty()) return;
  for (int f = state.frame; f < frame_count(state, data); ++f)
    if (data.forecast(0, state.scene, f, state.horizon)) {
      state.frame = f;
      return;
    }
}

bool advance_playback(ViewState& state, const StudioData& data, double dt) {
  if (!state.playing) return false;
  state.playback_clock += dt * state.speed;
  const double period = 1.0 / kPlaybackFramesPerSecond;
  if (state.playback_clock < period) return false;
  const int steps = int(state.playback_clock / period);
  state.playback_clock -= steps * period;
  const int n = frame_count(state, data);
  state.frame = (state.frame + steps) % std::max(n, 1);
  return true;
}

double seconds_to_next_frame(const ViewState& state) {
  if (!state.playing) return std::numeric_limits<double>::infinity();
  const double period = 1.0 / kPlaybackFramesPerSecond;
  return std::max(0.0, (period - state.playback_clock) / std::max(state.speed, 0.01f));
}

}  // namespace occ::studio
