// occ generate: writes a procedural driving dataset in the Occ3D layout.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "scenes/error.h"
#include "scenes/generator.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct GenerateArgs {
  std::string out;
  GeneratorOptions options;
  bool force = false;
  bool quiet = false;
  bool no_lidar_mask = false, no_camera_mask = false;
  std::string labels = "lidar";
};

void run_generate(const GenerateArgs& args) {
  const fs::path out = args.out;
  if (fs::exists(out / kDatasetInfoFile) && !args.force)
    throw Error(out.string(), std::string("already holds a dataset (") + kDatasetInfoFile +
                                  "); choose another --out or pass --force to overwrite it");
  if (fs::exists(out) && !fs::is_directory(out))
    throw Error(out.string(), "exists and is not a folder");
  args.options.validate();

  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  ProgressFn progress;
  if (!args.quiet) {
    // A bar redrawn in place on a terminal (at most 10 updates/s); a line per 10 % in logs and CI.
    const bool tty = isatty(fileno(stderr));
    progress = [&, tty, last = -1.0, last_decile = -1](const GeneratorProgress& p) mutable {
      const double t = elapsed();
      const bool done = p.frames_done == p.frames_total;
      if (tty) {
        if (t - last < 0.1 && !done) return;
        last = t;
      } else {
        const int decile = p.frames_total ? 10 * p.frames_done / p.frames_total : 10;
        if (decile == last_decile) return;
        last_decile = decile;
      }
      const double fps = t > 0 ? p.frames_done / t : 0;
      const double eta = fps > 0 ? (p.frames_total - p.frames_done) / fps : 0;
      const int width = 30, fill = p.frames_total ? width * p.frames_done / p.frames_total : width;
      std::fprintf(
          stderr, "%sgenerating [%-*s] %d/%d frames, %d/%d scenes, %.1f frames/s, ETA %.0f s %s",
          tty ? "\r" : "", width, std::string(size_t(fill), '#').c_str(), p.frames_done,
          p.frames_total, p.scenes_done, p.scenes_total, fps, eta, tty && !done ? "" : "\n");
    };
  }
  const Dataset ds = generate_dataset(args.options, out, progress);

  const double t = elapsed();
  size_t frames = 0;
  for (const Scene& s : ds.scenes) frames += s.frames.size();
  std::printf("wrote %zu scenes, %zu frames to %s in %.1f s (%.1f frames/s)\n", ds.scenes.size(),
              frames, out.string().c_str(), t, t > 0 ? frames / t : 0.0);
  for (const auto& [split, names] : ds.splits)
    std::printf("  %-5s %zu scenes\n", split.c_str(), names.size());
  std::printf("inspect it with: occ info %s\n", out.string().c_str());
}

}  // namespace

void add_generate_command(CLI::App& app) {
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "generate",
      "Generate a procedural 4D driving dataset in the Occ3D-nuScenes layout.\n"
      "Each scene is a seeded town (roads with lanes, 4-way and T intersections, bends and curves, "
      "sidewalks, crosswalks, buildings, vegetation, poles, fences, road works) with traffic of "
      "the ten "
      "nuScenes classes and an ego drive; every 2 Hz keyframe is voxelised into the 200x200x16 "
      "grid "
      "(0.4 m) around the ego with LiDAR and camera visibility masks. Writes "
      "OUT/gts/<scene>/<token>/labels.npz and OUT/occ_infos.json (ego poses, agents, ego futures, "
      "commands, train/val splits). The same seed and options give byte-identical files.");
  cmd->add_option("--out,-o", args->out,
                  "Output folder (created; must not already hold a dataset unless --force)")
      ->required();
  cmd->add_option("--scenes,-n", args->options.scenes, "Number of scenes")->capture_default_str();
  cmd->add_option("--frames", args->options.frames,
                  "Keyframes per scene at 2 Hz (40 = 20 s, like nuScenes)")
      ->capture_default_str();
  cmd->add_option("--seed", args->options.seed,
                  "Random seed; scene i of seed S is the same in every run")
      ->capture_default_str();
  cmd->add_option("--val-ratio", args->options.val_ratio,
                  "Share of scenes in the val split (the rest is train)")
      ->capture_default_str();
  cmd->add_option("--threads", args->options.threads, "Worker threads (0 = all cores)")
      ->capture_default_str();
  cmd->add_option("--labels", args->labels,
                  "How labels are made: lidar = Occ3D's pipeline (the scene's 20 Hz LiDAR sweeps "
                  "accumulated, static world in world coordinates and agents in their box frames, "
                  "voxelised; voxels no ray hit are free); solid = the modelled world voxelised "
                  "(filled objects, ground everywhere; for tests and pictures)")
      ->check(CLI::IsMember({"lidar", "solid"}))
      ->capture_default_str();
  cmd->add_option("--lidar-beams", args->options.lidar_beams,
                  "Beams of the simulated spinning LiDAR")
      ->capture_default_str();
  cmd->add_option("--sweep-interleave", args->options.sweep_interleave,
                  "lidar labels: each 20 Hz sweep casts every n-th of 1080 azimuths (n consecutive "
                  "sweeps make one full revolution); smaller = denser hits, slower")
      ->capture_default_str();
  cmd->add_option(
         "--camera-step", args->options.camera_step_deg,
         "Angular spacing of camera rays in degrees (smaller = denser camera mask, slower)")
      ->capture_default_str();
  cmd->add_flag("--no-lidar-mask", args->no_lidar_mask,
                "Do not compute mask_lidar (not written to labels.npz)");
  cmd->add_flag("--no-camera-mask", args->no_camera_mask,
                "Do not compute mask_camera (not written to labels.npz)");
  cmd->add_option("--vehicle-density", args->options.vehicle_density,
                  "Scale of moving traffic (1 = default)")
      ->capture_default_str();
  cmd->add_option("--pedestrian-density", args->options.pedestrian_density,
                  "Scale of walking pedestrians")
      ->capture_default_str();
  cmd->add_option("--parked-density", args->options.parked_density,
                  "Scale of cars parked at the kerb")
      ->capture_default_str();
  cmd->add_option("--scene-prefix", args->options.scene_prefix,
                  "Scene folder names: <prefix>0000, <prefix>0001, ...")
      ->capture_default_str();
  cmd->add_flag("--force", args->force, "Overwrite a dataset already in --out");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress bar on stderr");
  cmd->callback([args] {
    args->options.lidar_mask = !args->no_lidar_mask;
    args->options.camera_mask = !args->no_camera_mask;
    args->options.labels = args->labels == "solid" ? LabelMode::Solid : LabelMode::Lidar;
    run_generate(*args);
  });
}

}  // namespace occ::app
