// occ render: one occupancy frame (or a forecast diffed against its ground truth) to a PNG, with
// the Embree or GL backend, any camera preset, trajectories, and a golden-image compare mode.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/view_options.h"
#include "exports/png.h"
#include "render/renderer.h"
#include "scenes/classes.h"
#include "scenes/error.h"
#include "views/frame_render.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct RenderArgs {
  std::string input, output, diff, backend = "embree", size = "1920x1080";
  std::string palette = "occworld", mask = "show", diff_mode = "all", trajectory = "auto";
  std::string background = "sky", ego_model, plan, gl = "auto", hide;
  CameraArgs camera{"chase"};
  float sun_azimuth = 135, sun_elevation = 50, sun = 1.0f, ambient = 0.45f;
  bool no_shadows = false, ao = false, no_ego = false, no_ground = false, no_edges = false;
  int ssaa = 1, ao_samples = 8;
  std::string quality;
  std::string compare;
  long threshold = 0;
  int tolerance = 2;
  bool update = false;
};

std::optional<Rgb> parse_hex_color(const std::string& s) {
  if (s.size() != 7 || s[0] != '#') return std::nullopt;
  unsigned v = 0;
  if (std::sscanf(s.c_str() + 1, "%06x", &v) != 1) return std::nullopt;
  return Rgb{uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)};
}

// The options as a views::FrameRenderJob (views/frame_render.h renders it).
views::FrameRenderJob render_job(const RenderArgs& a) {
  views::FrameRenderJob job;
  job.frame = a.input;
  job.diff = a.diff;
  if (!a.diff.empty()) {
    const auto dm = parse_diff_mode(a.diff_mode);
    if (!dm) throw Error("--diff-mode", "expected all or errors, got '" + a.diff_mode + "'");
    job.diff_mode = *dm;
  }
  RenderScene& scene = job.look;
  const auto palette = parse_palette(a.palette);
  if (!palette) throw Error("--palette", "expected occworld or nuscenes, got '" + a.palette + "'");
  scene.palette = *palette;
  const auto mask = parse_mask_mode(a.mask);
  if (!mask) throw Error("--mask", "expected show, dim or hide, got '" + a.mask + "'");
  scene.mask_mode = *mask;
  if (a.trajectory != "auto" && a.trajectory != "gt" && a.trajectory != "none")
    throw Error("--trajectory", "expected auto, gt or none, got '" + a.trajectory + "'");
  job.trajectory = a.trajectory == "gt"     ? views::TrajectoryMode::Required
                   : a.trajectory == "none" ? views::TrajectoryMode::None
                                            : views::TrajectoryMode::Auto;
  job.plan = a.plan;
  std::stringstream hidden(a.hide);
  for (std::string name; std::getline(hidden, name, ',');) {
    const auto c = class_id(name);
    if (!c || *c >= kNumSemanticClasses)
      throw Error("--hide", "'" + name + "' is not a class name (docs/RENDERING.md lists them)");
    job.hide.push_back(*c);
  }

  scene.ego.visible = !a.no_ego;
  scene.ego.model_path = a.ego_model;
  scene.light.sun_azimuth_deg = a.sun_azimuth;
  scene.light.sun_elevation_deg = a.sun_elevation;
  scene.light.sun_intensity = a.sun;
  scene.light.ambient_intensity = a.ambient;
  scene.light.shadows = !a.no_shadows;
  scene.quality.supersample = a.ssaa;
  scene.quality.ambient_occlusion = a.ao;
  scene.quality.ao_samples = a.ao_samples;
  scene.quality.voxel_edges = !a.no_edges;
  if (!a.quality.empty()) {
    if (a.quality == "fast") {
      scene.quality.supersample = 1;
      scene.quality.ambient_occlusion = false;
    } else if (a.quality == "high") {
      scene.quality.supersample = 2;
      scene.quality.ambient_occlusion = true;
      scene.quality.ao_samples = 6;
    } else if (a.quality == "paper") {
      scene.quality.supersample = 3;
      scene.quality.ambient_occlusion = true;
      scene.quality.ao_samples = 12;
    } else {
      throw Error("--quality", "expected fast, high or paper, got '" + a.quality + "'");
    }
  }
  scene.background.ground_plane = !a.no_ground;
  if (a.background == "sky") {
    scene.background.kind = BackgroundKind::Sky;
  } else if (a.background == "transparent") {
    scene.background.kind = BackgroundKind::Transparent;
  } else if (a.background == "white") {
    scene.background.kind = BackgroundKind::Solid;
    scene.background.color = Rgb{255, 255, 255};
  } else if (auto c = parse_hex_color(a.background)) {
    scene.background.kind = BackgroundKind::Solid;
    scene.background.color = *c;
  } else {
    throw Error("--background",
                "expected sky, white, transparent or #RRGGBB, got '" + a.background + "'");
  }

  job.camera = camera_choice(a.camera);
  std::tie(job.width, job.height) = parse_size(a.size, 1);
  const auto backend = parse_backend(a.backend);
  if (!backend) throw Error("--backend", "expected embree or gl, got '" + a.backend + "'");
  job.backend = *backend;
  const auto gl = parse_gl_context(a.gl);
  if (!gl) throw Error("--gl", "expected auto, egl or osmesa, got '" + a.gl + "'");
  job.gl_context = *gl;
  return job;
}

void run_render(const RenderArgs& a) {
  // Steps 1-3: the scene, the camera, the render (views/frame_render.h).
  const views::FrameRenderJob job = render_job(a);
  const views::FrameRenderResult r = views::render_frame(job);
  const RenderOutput& out = r.output;
  const int w = job.width, h = job.height;
  std::fprintf(stderr, "occ render: %s %dx%d %s in %.1f ms (%s)\n", job.camera.view.c_str(), w, h,
               job.diff.empty() ? "frame" : "diff", out.milliseconds, r.renderer.c_str());

  // Step 4: write and/or compare.
  if (!a.output.empty()) {
    write_png(a.output, out.color);
    std::fprintf(stderr, "occ render: wrote %s\n", a.output.c_str());
  }
  if (!a.compare.empty()) {
    std::error_code ec;
    if (a.update || !fs::exists(a.compare, ec)) {
      if (!a.update)
        throw Error(a.compare, "reference image does not exist (use --update to create it)");
      write_png(a.compare, out.color);
      std::fprintf(stderr, "occ render: updated reference %s\n", a.compare.c_str());
      return;
    }
    const ImageRGBA ref = read_png(a.compare);
    const ImageCompare cmp = compare_images(out.color, ref, a.tolerance);
    if (!cmp.same_size)
      throw Error(a.compare, "reference is " + std::to_string(ref.width) + "x" +
                                 std::to_string(ref.height) + ", render is " + std::to_string(w) +
                                 "x" + std::to_string(h));
    std::fprintf(stderr, "occ render: %lld pixels differ from %s (threshold %ld, tolerance %d)\n",
                 (long long)cmp.differing_pixels, a.compare.c_str(), a.threshold, a.tolerance);
    if (!cmp.within(a.threshold)) {
      const fs::path diff_path = fs::path(a.compare).replace_extension(".diff.png");
      write_png(diff_path, difference_image(out.color, ref, a.tolerance));
      throw Error(a.compare, std::to_string(cmp.differing_pixels) + " pixels differ (threshold " +
                                 std::to_string(a.threshold) +
                                 "); difference image: " + diff_path.string());
    }
  } else if (a.output.empty()) {
    throw Error("occ render", "nothing to do: give -o OUT.png and/or --compare REF.png");
  }
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render one occupancy frame (or a forecast diffed against truth) to a PNG");
  cmd->add_option("frame", args->input,
                  "DATASET:SCENE:FRAME (FRAME an index or a token), or a labels.npz (or a folder "
                  "holding one); see docs/RENDERING.md, \"Frame references\"")
      ->required();
  cmd->add_option("-o,--output", args->output, "output PNG (written atomically)");
  add_camera_options(cmd, args->camera, "camera: bev, chase, front, orbit, overview or custom");
  cmd->add_option("--backend", args->backend, "embree (ray tracing) or gl (rasterising)")
      ->capture_default_str();
  cmd->add_option("--gl", args->gl,
                  "GL context for --backend gl: auto (EGL if it initialises, else OSMesa), egl "
                  "or osmesa")
      ->capture_default_str();
  cmd->add_option("--size", args->size, "image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--palette", args->palette, "occworld or nuscenes")->capture_default_str();
  cmd->add_option("--mask", args->mask, "voxels outside mask_camera: show, dim or hide")
      ->capture_default_str();
  cmd->add_option("--diff", args->diff,
                  "ground truth to diff against (same forms as FRAME); FRAME is the forecast");
  cmd->add_option("--diff-mode", args->diff_mode, "all (correct voxels too) or errors")
      ->capture_default_str();
  cmd->add_option("--trajectory", args->trajectory,
                  "ego future from the dataset (green): auto (when known), gt (required) or none")
      ->capture_default_str();
  cmd->add_option("--plan", args->plan,
                  "a forecast.npz whose predicted ego path is overlaid (amber, dashed); "
                  "FRAME should be that forecast's last observed frame");
  cmd->add_option("--hide", args->hide,
                  "classes drawn as free space, comma-separated names (e.g. vegetation,terrain)");
  cmd->add_option("--sun-azimuth", args->sun_azimuth, "sun azimuth in degrees from +x towards +y")
      ->capture_default_str();
  cmd->add_option("--sun-elevation", args->sun_elevation, "sun elevation in degrees (0..90)")
      ->capture_default_str();
  cmd->add_option("--sun", args->sun, "direct light intensity")->capture_default_str();
  cmd->add_option("--ambient", args->ambient, "sky light intensity")->capture_default_str();
  cmd->add_flag("--no-shadows", args->no_shadows, "no sun shadows");
  cmd->add_flag("--ao", args->ao, "ray-traced ambient occlusion (Embree)");
  cmd->add_option("--ao-samples", args->ao_samples, "AO rays per sample (1..64)")
      ->capture_default_str();
  cmd->add_option("--ssaa", args->ssaa, "supersampling per axis (1..4; 2 = 4 samples per pixel)")
      ->capture_default_str();
  cmd->add_option("--quality", args->quality,
                  "preset: fast (1 spp), high (4 spp + AO), paper (9 spp + 12 AO rays); overrides "
                  "--ssaa/--ao");
  cmd->add_option("--background", args->background, "sky, white, transparent or #RRGGBB")
      ->capture_default_str();
  cmd->add_flag("--no-ground", args->no_ground, "no ground plane around the grid");
  cmd->add_flag("--no-edges", args->no_edges, "no voxel edge lines");
  cmd->add_flag("--no-ego", args->no_ego, "do not draw the ego vehicle");
  cmd->add_option("--ego-model", args->ego_model,
                  "ego vehicle model file (any format assimp reads; +x forward, +z up)");
  cmd->add_option("--compare", args->compare,
                  "golden mode: compare with this reference PNG, fail above --threshold pixels");
  cmd->add_option("--threshold", args->threshold, "golden mode: differing pixels allowed")
      ->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance,
                  "golden mode: per-channel difference that still counts as equal")
      ->capture_default_str();
  cmd->add_flag("--update", args->update,
                "golden mode: rewrite the reference instead of comparing");
  cmd->callback([args]() { run_render(*args); });
}

}  // namespace occ::app
