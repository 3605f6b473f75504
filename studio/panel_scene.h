// What one studio panel draws for the current view state: the RenderScene (truth, forecast or
// their diff, hidden classes removed, the ground-truth ego path) the CLI's renderer takes.
// Until views/ (issue 15's shared view layer) lands this is the studio's own small version.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "render/render_scene.h"
#include "studio/view_state.h"

namespace occ::studio {

class StudioData;

// Everything the scene depends on (not the camera): equal keys give equal scenes.
struct PanelSceneKey {
  int scene = -1, frame = -1, horizon = -1, kind = -1, forecaster = -1;
  uint32_t visible_bits = 0;
  int diff_mode = 0;
  bool shadows = true, trajectory = true;
  bool operator==(const PanelSceneKey& o) const;
  bool operator!=(const PanelSceneKey& o) const { return !(*this == o); }
};

PanelSceneKey panel_scene_key(const ViewState& state, const PanelSpec& panel);

// nullopt when the panel has nothing to show (no forecast at this frame and horizon).
std::optional<RenderScene> panel_scene(const ViewState& state, const PanelSpec& panel,
                                       StudioData& data);

}  // namespace occ::studio
