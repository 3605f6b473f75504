// A studio viewport's RenderScene: what views::make_panel() (the panel every view draws: occ
// video, occ figure, occ render) shows for the current frame and horizon, with the hidden classes
// taken out, plus the key the prepared-scene cache tells scenes apart by.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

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

// The look every studio panel shares (shadows; no class-id pass: hover reads the grids).
RenderScene studio_look(const ViewState& state);
// The classes the state hides, for views::hide_classes and occ render --hide.
std::vector<int> hidden_classes(const ViewState& state);

// nullopt when the panel has nothing to show (no forecast at this frame and horizon).
std::optional<RenderScene> panel_scene(const ViewState& state, const PanelSpec& panel,
                                       StudioData& data);

}  // namespace occ::studio
