#include "views/frame_render.h"

#include <cstdio>
#include <optional>

#include "analysis/forecast_io.h"
#include "render/scene_geometry.h"
#include "scenes/error.h"
#include "views/frame_ref.h"
#include "views/panel.h"
#include "views/panel_text.h"
#include "views/path_overlay.h"

namespace occ::views {
namespace {

// The scene before the hidden classes are taken out (the camera's ego height is measured on it).
RenderScene scene_of(const FrameRenderJob& job) {
  RenderScene scene = job.look;
  scene.truth.reset();
  scene.trajectories.clear();
  LoadedFrame main = load_frame(parse_frame_ref(job.frame));
  std::optional<LoadedFrame> truth;
  if (!job.diff.empty()) {
    truth = load_frame(parse_frame_ref(job.diff));
    scene.truth = truth->grid;
    scene.diff_mode = job.diff_mode;
  }
  // Trajectories: the dataset's ego future (ground truth); in diff mode the truth frame's.
  const LoadedFrame& path_frame = truth && truth->frame() ? *truth : main;
  if (job.trajectory == TrajectoryMode::Required && !path_frame.frame())
    throw Error(job.frame,
                "--trajectory gt needs a dataset frame (DATASET_DIR:SCENE:INDEX or a "
                "labels.npz inside a dataset)");
  if (!truth) {
    // A frame alone is the truth panel every view draws (views/panel.h).
    PanelSample sample;
    sample.scene = main.scene();
    sample.shown = main.frame_index;
    sample.truth = &main.grid;
    PanelStyle style;
    style.paths = job.trajectory != TrajectoryMode::None && main.frame() != nullptr;
    PanelView view = make_panel(PanelKind::Truth, sample, scene, style);
    scene = std::move(view.scene);
  } else {
    scene.grid = std::move(main.grid);
    if (job.trajectory != TrajectoryMode::None && path_frame.frame())
      if (auto o = path_overlay(path_frame.frame()->ego_future, 0, PathRole::Truth, {}))
        scene.trajectories.push_back(*o);
  }
  if (!job.plan.empty()) {
    // The forecast's predicted ego path, in the ego frame of its last observed frame (which
    // should be FRAME, so that it shares a frame with the ground-truth future).
    const Forecast f = read_forecast_file(job.plan);
    if (auto o = path_overlay(f.ego_trajectory, 0, PathRole::Predicted,
                              {TrajectoryStyle::Dashed, 0.18f}))
      scene.trajectories.push_back(*o);
  }
  return scene;
}

}  // namespace

FrameRenderResult render_frame(const FrameRenderJob& job, Renderer* renderer) {
  RenderScene scene = scene_of(job);
  FrameRenderResult r;
  r.camera = choose_camera(job.camera, scene.grid.spec, job.width, job.height,
                           estimate_ego_ground(scene.truth ? *scene.truth : scene.grid));
  hide_classes(scene, job.hide);
  std::unique_ptr<Renderer> own;
  if (renderer == nullptr) {
    own = create_renderer(job.backend, RendererOptions{job.gl_context});
    renderer = own.get();
  }
  r.output = renderer->render(scene, r.camera);
  r.renderer = renderer->description();
  return r;
}

std::vector<std::string> render_arguments(const FrameRenderJob& job) {
  std::vector<std::string> a{job.frame};
  const RenderScene defaults;
  const RenderScene& l = job.look;
  if (!job.diff.empty())
    a.insert(a.end(),
             {"--diff", job.diff, "--diff-mode", std::string(diff_mode_name(job.diff_mode))});
  if (job.trajectory != TrajectoryMode::Auto)
    a.insert(a.end(), {"--trajectory", job.trajectory == TrajectoryMode::None ? "none" : "gt"});
  if (!job.plan.empty()) a.insert(a.end(), {"--plan", job.plan});
  if (!job.hide.empty()) {
    std::string names;
    for (int c : job.hide) names += (names.empty() ? "" : ",") + std::string(class_name(c));
    a.insert(a.end(), {"--hide", names});
  }
  const std::vector<std::string> cam = camera_arguments(job.camera);
  a.insert(a.end(), cam.begin(), cam.end());
  a.insert(a.end(), {"--size", std::to_string(job.width) + "x" + std::to_string(job.height),
                     "--backend", std::string(backend_name(job.backend))});
  if (job.gl_context != GlContextKind::Auto)
    a.insert(a.end(), {"--gl", std::string(gl_context_name(job.gl_context))});
  if (l.palette != defaults.palette)
    a.insert(a.end(), {"--palette", std::string(palette_name(l.palette))});
  if (l.mask_mode != defaults.mask_mode)
    a.insert(a.end(), {"--mask", std::string(mask_mode_name(l.mask_mode))});
  if (l.light.sun_azimuth_deg != defaults.light.sun_azimuth_deg)
    a.insert(a.end(), {"--sun-azimuth", exact(l.light.sun_azimuth_deg)});
  if (l.light.sun_elevation_deg != defaults.light.sun_elevation_deg)
    a.insert(a.end(), {"--sun-elevation", exact(l.light.sun_elevation_deg)});
  if (l.light.sun_intensity != defaults.light.sun_intensity)
    a.insert(a.end(), {"--sun", exact(l.light.sun_intensity)});
  if (l.light.ambient_intensity != defaults.light.ambient_intensity)
    a.insert(a.end(), {"--ambient", exact(l.light.ambient_intensity)});
  if (!l.light.shadows) a.push_back("--no-shadows");
  if (l.quality.supersample != 1)
    a.insert(a.end(), {"--ssaa", std::to_string(l.quality.supersample)});
  if (l.quality.ambient_occlusion) {
    a.push_back("--ao");
    a.insert(a.end(), {"--ao-samples", std::to_string(l.quality.ao_samples)});
  }
  if (!l.quality.voxel_edges) a.push_back("--no-edges");
  if (!l.background.ground_plane) a.push_back("--no-ground");
  if (l.background.kind == BackgroundKind::Transparent) {
    a.insert(a.end(), {"--background", "transparent"});
  } else if (l.background.kind == BackgroundKind::Solid) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "#%02x%02x%02x", l.background.color.r, l.background.color.g,
                  l.background.color.b);
    a.insert(a.end(), {"--background", hex});
  }
  if (!l.ego.visible) a.push_back("--no-ego");
  if (!l.ego.model_path.empty()) a.insert(a.end(), {"--ego-model", l.ego.model_path});
  return a;
}

}  // namespace occ::views
