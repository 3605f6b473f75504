#include "studio/exports.h"

#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "exports/png.h"
#include "render/scene_geometry.h"
#include "scenes/error.h"
#include "studio/panel_scene.h"
#include "studio/studio_data.h"

namespace occ::studio {
namespace {

// A dataset frame as every command names it (views/frame_ref.h), or the single file.
std::string frame_ref(const StudioData& data, int scene, int frame) {
  if (data.single_file()) return data.truth_path(0, 0).string();
  return data.dataset().root + ":" + data.dataset().scenes[size_t(scene)].name + ":" +
         std::to_string(frame);
}

// The studio's camera as the commands take it: the preset while it is unmoved, else its pose.
views::CameraChoice camera_of(const ViewState& state, StudioData& data, int w, int h) {
  views::CameraChoice c;
  if (!state.camera.moved()) {
    c.view = state.camera.preset();
    return c;
  }
  const float ego = estimate_ego_ground(*data.truth(state.scene, state.frame));
  return views::custom_choice(state.camera.at_size(w, h, GridSpec::occ3d(), ego));
}

// The anchor of the forecast on screen (made at frame - horizon), else the frame itself.
int figure_anchor(const ViewState& state, StudioData& data) {
  const int anchor = state.frame - state.horizon;
  if (anchor >= 0 && data.forecast_sample(0, state.scene, anchor)) return anchor;
  return state.frame;
}

}  // namespace

std::filesystem::path make_export_dir(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  if (dir.empty()) {
    std::string tmpl = (fs::temp_directory_path() / "occ-studio-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr)
      throw Error(tmpl, "cannot create the studio's export folder");
    return tmpl;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string(), "cannot create: " + ec.message());
  return dir;
}

const char* export_label(ExportKind kind) {
  switch (kind) {
    case ExportKind::Png:
      return "PNG";
    case ExportKind::FigurePdf:
      return "Figure PDF";
    case ExportKind::FigureSvg:
      return "Figure SVG";
    case ExportKind::Video:
      return "MP4";
    case ExportKind::Gltf:
      return "glTF";
  }
  return "?";
}

std::string export_unavailable(ExportKind kind, const ViewState& state, const StudioData& data) {
  if (kind == ExportKind::Png || kind == ExportKind::Gltf) return "";
  if (data.single_file()) return "a single labels.npz has no scene to make it from";
  if ((kind == ExportKind::FigurePdf || kind == ExportKind::FigureSvg) && data.forecasts().empty())
    return "a figure needs forecasts (open with -f FORECAST_DIR)";
  (void)state;
  return "";
}

std::vector<std::string> ExportJob::command() const {
  std::vector<std::string> a;
  auto append = [&](const char* name, const std::vector<std::string>& args) {
    a.push_back(name);
    a.insert(a.end(), args.begin(), args.end());
  };
  switch (kind) {
    case ExportKind::Png:
      append("render", views::render_arguments(render));
      a.insert(a.end(), {"-o", output.string()});
      break;
    case ExportKind::FigurePdf:
    case ExportKind::FigureSvg:
      append("figure", views::figure_arguments(figure));
      break;
    case ExportKind::Video:
      append("video", views::video_arguments(video));
      break;
    case ExportKind::Gltf:
      append("export-mesh", views::export_mesh_arguments(mesh));
      break;
  }
  return a;
}

ExportJob plan_export(ExportKind kind, const ViewState& state, StudioData& data, int panel_width,
                      int panel_height, GlContextKind gl, const std::filesystem::path& output) {
  const std::string why = export_unavailable(kind, state, data);
  if (!why.empty()) throw Error(export_label(kind), why);
  ExportJob job;
  job.kind = kind;
  job.output = output;
  const Scene& scene = data.dataset().scenes[size_t(state.scene)];
  const int w = std::max(panel_width, 16), h = std::max(panel_height, 16);
  switch (kind) {
    case ExportKind::Png: {
      views::FrameRenderJob& r = job.render;
      r.frame = frame_ref(data, state.scene, state.frame);
      r.trajectory = state.trajectory ? views::TrajectoryMode::Auto : views::TrajectoryMode::None;
      r.hide = hidden_classes(state);
      r.look = studio_look(state);
      r.camera = camera_of(state, data, w, h);
      r.width = w;
      r.height = h;
      r.backend = Backend::GL;
      r.gl_context = gl;
      const std::vector<PanelSpec> panels = panels_for(state, data);
      for (size_t i = 1; i < panels.size(); ++i)
        job.other_panels.push_back(panel_scene(state, panels[i], data));
      break;
    }
    case ExportKind::FigurePdf:
    case ExportKind::FigureSvg: {
      views::FigureJob& f = job.figure;
      const int anchor = figure_anchor(state, data);
      int steps = int(scene.frames.size()) - 1 - anchor;
      for (const ForecastSource& fc : data.forecasts()) {
        steps = std::min(steps, fc.manifest.horizon);
        f.forecasts.push_back(fc.dir.string());
        f.labels.push_back(fc.label);
      }
      if (steps < 1)
        throw Error(export_label(kind), "frame " + std::to_string(anchor) +
                                            " is the scene's last: no future steps to show");
      f.reference = frame_ref(data, state.scene, anchor);
      f.steps.clear();
      for (int s = 1; s <= steps; ++s) f.steps += (s > 1 ? "," : "") + std::to_string(s);
      f.outputs = {output.string()};
      f.view = state.camera.preset();
      f.backend = "gl";
      f.gl = std::string(gl_context_name(gl));
      f.diff = state.show_diff ? "first" : "none";
      f.diff_mode = std::string(diff_mode_name(state.diff_mode));
      f.convention = state.convention == MetricConvention::Occ3D ? "occ3d" : "occworld";
      f.no_trajectories = !state.trajectory;
      f.quiet = true;
      break;
    }
    case ExportKind::Video: {
      views::VideoJob& v = job.video;
      v.data = data.dataset().root;
      v.scene = scene.name;
      for (const ForecastSource& fc : data.forecasts()) {
        v.forecasts.push_back(fc.dir);
        v.labels.push_back(fc.label);
      }
      // The layout on screen: truth alone, beside the forecast, with its diff, or every forecast.
      v.layout = v.forecasts.empty()      ? views::VideoLayout::Single
                 : v.forecasts.size() > 1 ? views::VideoLayout::Grid
                 : state.show_diff        ? views::VideoLayout::Triple
                                          : views::VideoLayout::SideBySide;
      v.walk = views::VideoWalk::Rolling;
      v.horizon_steps = std::max(1, state.horizon);
      v.camera = camera_of(state, data, w, h);
      v.backend = Backend::GL;
      v.gl_context = gl;
      v.width = 1280;
      v.height = 720;
      v.fps = 2;
      v.output = output;
      v.convention = state.convention;
      v.video.preset = "ultrafast";  // occ video's default
      v.shadows = state.shadows;
      v.trajectories = state.trajectory;
      break;
    }
    case ExportKind::Gltf: {
      views::FrameMeshJob& m = job.mesh;
      m.frame = frame_ref(data, state.scene, state.frame);
      m.output = output.string();
      m.trajectory = state.trajectory ? "tube" : "none";
      break;
    }
  }
  return job;
}

void run_export(const ExportJob& job, const std::function<void(double)>& progress,
                const std::atomic<bool>* cancel, std::unique_ptr<Renderer>& renderer) {
  switch (job.kind) {
    case ExportKind::Png: {
      if (!renderer)
        renderer = create_renderer(Backend::GL, RendererOptions{job.render.gl_context});
      const size_t n = 1 + job.other_panels.size();
      const views::FrameRenderResult truth = views::render_frame(job.render, renderer.get());
      progress(1.0 / double(n));
      if (job.other_panels.empty()) {
        write_png(job.output, truth.output.color);  // as occ render writes it
        break;
      }
      std::vector<ImageRGBA> images{truth.output.color};
      for (const auto& scene : job.other_panels) {
        if (cancel && cancel->load()) throw Error(job.output.string(), "export cancelled");
        if (scene) {
          RenderScene s = *scene;
          s.outputs.depth = false;
          images.push_back(renderer->render(s, truth.camera).color);
        } else {
          images.emplace_back(truth.camera.width, truth.camera.height, 0x2a2d33ff);
        }
        progress(double(images.size()) / double(n));
      }
      const int gap = 4;
      int width = 0, height = 0;
      for (const ImageRGBA& im : images) {
        width += im.width + (width > 0 ? gap : 0);
        height = std::max(height, im.height);
      }
      ImageRGBA sheet(width, height, 0xffffffff);
      int x0 = 0;
      for (const ImageRGBA& im : images) {
        for (int y = 0; y < im.height; ++y)
          std::copy(im.at(0, y), im.at(0, y) + size_t(im.width) * 4, sheet.at(x0, y));
        x0 += im.width + gap;
      }
      write_png(job.output, sheet);
      break;
    }
    case ExportKind::FigurePdf:
    case ExportKind::FigureSvg: {
      views::FigureJob f = job.figure;
      f.progress = [&](size_t done, size_t total) {
        // Called after each panel: a cancel (the studio closing) stops the figure there, before
        // anything is written.
        if (cancel && cancel->load()) throw Error(job.output.string(), "export cancelled");
        progress(total ? double(done) / double(total) : 1.0);
      };
      views::make_figure(f);
      break;
    }
    case ExportKind::Video: {
      views::VideoJob v = job.video;
      v.progress = [&](int64_t done, int64_t total) {
        progress(total ? double(done) / double(total) : 1.0);
      };
      v.cancel = cancel;
      views::make_video(v);
      break;
    }
    case ExportKind::Gltf:
      views::export_frame_mesh(job.mesh);
      break;
  }
  progress(1.0);
}

ExportWorker::ExportWorker(std::function<void()> wake)
    : wake_(std::move(wake)),
      worker_([this](ExportTicket& t, const std::atomic<bool>& cancel) { handle(t, cancel); },
              [this] { renderer_.reset(); }) {}

std::shared_ptr<ExportTicket> ExportWorker::submit(ExportJob job, std::string name) {
  auto ticket = std::make_shared<ExportTicket>();
  ticket->job = std::move(job);
  ticket->name = std::move(name);
  worker_.submit(ticket);
  return ticket;
}

void ExportWorker::handle(ExportTicket& t, const std::atomic<bool>& cancel) {
  int last_step = -1;
  auto progress = [&](double p) {
    t.progress.store(std::clamp(p, 0.0, 1.0));
    const int step = int(std::floor(p * 50));
    if (step != last_step) {
      last_step = step;
      t.changed.store(true);
      wake_();
    }
  };
  try {
    run_export(t.job, progress, &cancel, renderer_);
  } catch (const std::exception& e) {
    t.error = e.what();
  }
  t.finished.store(true);
  t.changed.store(true);
  wake_();
}

}  // namespace occ::studio
