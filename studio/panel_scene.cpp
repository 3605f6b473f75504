#include "studio/panel_scene.h"

#include "studio/studio_data.h"

namespace occ::studio {
namespace {

const Rgb kTruthPath{230, 25, 75};

OccupancyGrid without_hidden(const OccupancyGrid& grid, const ViewState& state) {
  OccupancyGrid g = grid;
  for (uint8_t& v : g.semantics)
    if (v < kNumSemanticClasses && !state.visible[v]) v = kFree;
  return g;
}

}  // namespace

bool PanelSceneKey::operator==(const PanelSceneKey& o) const {
  return scene == o.scene && frame == o.frame && horizon == o.horizon && kind == o.kind &&
         forecaster == o.forecaster && visible_bits == o.visible_bits && diff_mode == o.diff_mode &&
         shadows == o.shadows && trajectory == o.trajectory;
}

PanelSceneKey panel_scene_key(const ViewState& state, const PanelSpec& panel) {
  PanelSceneKey k;
  k.scene = state.scene;
  k.frame = state.frame;
  k.horizon = panel.kind == PanelKind::Truth ? 0 : state.horizon;
  k.kind = int(panel.kind);
  k.forecaster = panel.forecaster;
  for (int c = 0; c < kNumSemanticClasses; ++c)
    if (state.visible[size_t(c)]) k.visible_bits |= 1u << c;
  k.diff_mode = panel.kind == PanelKind::Diff ? int(state.diff_mode) : 0;
  k.shadows = state.shadows;
  k.trajectory = state.trajectory && panel.kind != PanelKind::Forecast;
  return k;
}

std::optional<RenderScene> panel_scene(const ViewState& state, const PanelSpec& panel,
                                       StudioData& data) {
  auto truth = data.truth(state.scene, state.frame);
  std::shared_ptr<const OccupancyGrid> forecast;
  if (panel.kind != PanelKind::Truth) {
    forecast = data.forecast(panel.forecaster, state.scene, state.frame, state.horizon);
    if (!forecast) return std::nullopt;
  }
  const bool filter = !state.all_visible();
  RenderScene scene;
  switch (panel.kind) {
    case PanelKind::Truth:
      scene.grid = filter ? without_hidden(*truth, state) : *truth;
      break;
    case PanelKind::Forecast:
      scene.grid = filter ? without_hidden(*forecast, state) : *forecast;
      break;
    case PanelKind::Diff:
      scene.grid = filter ? without_hidden(*forecast, state) : *forecast;
      scene.truth = filter ? without_hidden(*truth, state) : *truth;
      scene.diff_mode = state.diff_mode;
      break;
  }
  scene.light.shadows = state.shadows;
  scene.outputs.class_id = false;  // hover reads the grids; depth finds the voxel
  if (state.trajectory && panel.kind != PanelKind::Forecast) {
    const Frame& f = data.dataset().scenes[size_t(state.scene)].frames[size_t(state.frame)];
    TrajectoryOverlay o;
    for (size_t i = 0; i < f.ego_future.points.size(); ++i)
      if (i >= f.ego_future.valid.size() || f.ego_future.valid[i])
        o.points.emplace_back(float(f.ego_future.points[i].x()), float(f.ego_future.points[i].y()));
    o.color = kTruthPath;
    o.label = "ground truth";
    if (!o.points.empty()) scene.trajectories.push_back(std::move(o));
  }
  return scene;
}

}  // namespace occ::studio
