#include "studio/panel_scene.h"

#include "analysis/forecast_io.h"
#include "studio/studio_data.h"
#include "views/panel.h"

namespace occ::studio {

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
  k.trajectory = state.trajectory;
  return k;
}

RenderScene studio_look(const ViewState& state) {
  RenderScene look;
  look.light.shadows = state.shadows;
  look.outputs.class_id = false;
  return look;
}

std::vector<int> hidden_classes(const ViewState& state) {
  std::vector<int> hidden;
  for (int c = 0; c < kNumSemanticClasses; ++c)
    if (!state.visible[size_t(c)]) hidden.push_back(c);
  return hidden;
}

std::optional<RenderScene> panel_scene(const ViewState& state, const PanelSpec& panel,
                                       StudioData& data) {
  auto truth = data.truth(state.scene, state.frame);
  const Scene& scene = data.dataset().scenes[size_t(state.scene)];
  views::PanelSample sample;
  sample.scene = &scene;
  sample.shown = state.frame;
  sample.truth = truth.get();
  std::shared_ptr<const Forecast> forecast;
  if (panel.kind != PanelKind::Truth) {
    // The rolling walk: at frame n and horizon h, the forecast made at n - h, step h.
    if (!data.forecast(panel.forecaster, state.scene, state.frame, state.horizon))
      return std::nullopt;
    sample.anchor = state.frame - state.horizon;
    forecast = data.forecast_sample(panel.forecaster, state.scene, sample.anchor);
    if (!forecast) return std::nullopt;
    sample.forecast = forecast.get();
    sample.step = state.horizon - 1;
    const ForecastSource& f = data.forecasts()[size_t(panel.forecaster)];
    sample.where =
        forecast_sample_path(f.dir, scene.name, scene.frames[size_t(sample.anchor)].token).string();
  }
  RenderScene base = studio_look(state);
  base.diff_mode = state.diff_mode;
  views::PanelStyle style;  // the look of occ video: paths from the shown frame, over diffs too
  style.paths = state.trajectory;
  style.convention = state.convention;
  views::PanelView view = views::make_panel(panel.kind, sample, base, style);
  views::hide_classes(view.scene, hidden_classes(state));
  return std::move(view.scene);
}

}  // namespace occ::studio
