// occ info: what is in an Occ3D frame (labels.npz) or a dataset folder (gts/ + occ_infos.json).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "analysis/realism.h"
#include "app/commands.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct InfoArgs {
  std::string path;
  int sample_frames = 24;
  bool realism = false;
  std::string against;  // --realism: real frames to compare with
};

// --realism: the realism table of PATH's frames, beside AGAINST's when given.
void run_realism(const InfoArgs& args) {
  const RealismSummary data = summarise(realism_of_path(args.path, args.sample_frames));
  if (args.against.empty()) {
    std::printf("%s", format_realism(data, args.path).c_str());
    return;
  }
  const RealismSummary real = summarise(realism_of_path(args.against, args.sample_frames));
  std::printf("%s", format_realism(data, args.path, &real, args.against).c_str());
}

double percent(uint64_t part, uint64_t whole) {
  return whole ? 100.0 * double(part) / double(whole) : 0.0;
}

// A bar of eighth-blocks, `fraction` of `width` cells.
std::string bar(double fraction, int width) {
  static const char* kEighths[] = {"", "▏", "▎", "▍", "▌", "▋", "▊", "▉"};
  int eighths = int(std::lround(std::clamp(fraction, 0.0, 1.0) * width * 8));
  std::string s;
  for (int i = 0; i < eighths / 8; ++i) s += "█";
  s += kEighths[eighths % 8];
  return s;
}

void print_grid(const GridSpec& g) {
  Eigen::Vector3f hi = g.max_corner();
  std::printf("  grid       %d x %d x %d voxels of %.2f m: x [%g, %g) y [%g, %g) z [%g, %g) m\n",
              g.nx, g.ny, g.nz, double(g.voxel_size), double(g.origin.x()), double(hi.x()),
              double(g.origin.y()), double(hi.y()), double(g.origin.z()), double(hi.z()));
}

// Class histogram table: voxels, % of all voxels, % of occupied ones, and a bar of the latter.
void print_histogram(const std::array<uint64_t, kNumClasses>& h, uint64_t frames) {
  uint64_t total = std::accumulate(h.begin(), h.end(), uint64_t(0));
  uint64_t occupied = total - h[kFree];
  const char* per = frames > 1 ? "voxels/frame" : "voxels";
  std::printf("  %-2s %-20s %12s %8s %10s\n", "id", "class", per, "% all", "% occupied");
  for (int c = 0; c < kNumClasses; ++c) {
    if (h[size_t(c)] == 0) continue;
    double per_frame = double(h[size_t(c)]) / double(std::max<uint64_t>(frames, 1));
    if (c == kFree) {
      std::printf("  %2d %-20s %12.0f %7.2f %%\n", c, std::string(class_name(c)).c_str(), per_frame,
                  percent(h[size_t(c)], total));
    } else {
      double occ_share = percent(h[size_t(c)], occupied);
      std::printf("  %2d %-20s %12.0f %7.2f %% %8.2f %%  %s\n", c,
                  std::string(class_name(c)).c_str(), per_frame, percent(h[size_t(c)], total),
                  occ_share, bar(occ_share / 100.0, 20).c_str());
    }
  }
}

void info_frame(const fs::path& labels) {
  OccupancyGrid g = read_labels_npz(labels);
  std::printf("Occ3D frame %s\n", labels.string().c_str());
  print_grid(g.spec);
  const uint64_t total = g.spec.count();
  const uint64_t occupied = g.occupied_count();
  std::printf("  occupied   %llu voxels (%.2f %%)\n", (unsigned long long)occupied,
              percent(occupied, total));
  struct MaskLine {
    const char* name;
    const char* seen;
    const std::vector<uint8_t>* mask;
  };
  for (auto [name, seen, mask] :
       {MaskLine{"mask_lidar ", "observed by the LiDAR", &g.mask_lidar},
        MaskLine{"mask_camera", "visible from the cameras", &g.mask_camera}}) {
    if (mask->empty()) {
      std::printf("  %s absent\n", name);
      continue;
    }
    uint64_t on = 0, occ_on = 0;
    for (size_t n = 0; n < mask->size(); ++n) {
      on += (*mask)[n];
      occ_on += (*mask)[n] && g.semantics[n] != kFree;
    }
    std::printf("  %s %llu voxels %s (%.2f %%), %llu of them occupied\n", name,
                (unsigned long long)on, seen, percent(on, total), (unsigned long long)occ_on);
  }
  std::printf("\n");
  print_histogram(g.histogram(), 1);
}

struct Stats {
  double mean = 0, p50 = 0, p95 = 0, max = 0;
};
Stats stats_of(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  // Linear interpolation between order statistics (numpy's default percentile).
  auto q = [&](double p) {
    double pos = p * double(v.size() - 1);
    size_t lo = size_t(std::floor(pos)), hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (v[hi] - v[lo]) * (pos - double(lo));
  };
  s.p50 = q(0.5);
  s.p95 = q(0.95);
  s.max = v.back();
  return s;
}

void info_dataset(const fs::path& root, int sample_frames) {
  Dataset ds = read_dataset(root);
  size_t frames = 0;
  double duration = 0;
  for (const auto& s : ds.scenes) {
    frames += s.frames.size();
    if (s.frames.size() > 1) duration += s.frames.back().timestamp - s.frames.front().timestamp;
  }
  std::printf("Dataset %s (%s)\n", root.string().c_str(), kDatasetInfoFile);
  std::printf("  scenes     %zu, %zu frames (%.1f per scene), %.1f min of driving\n",
              ds.scenes.size(), frames,
              ds.scenes.empty() ? 0.0 : double(frames) / double(ds.scenes.size()), duration / 60.0);
  if (ds.splits.empty()) {
    std::printf("  splits     none\n");
  } else {
    std::string line;
    for (const auto& [name, members] : ds.splits) {
      size_t n = 0;
      for (const Scene* s : ds.split(name)) n += s->frames.size();
      if (!line.empty()) line += ", ";
      line += name + " " + std::to_string(members.size()) + " scenes / " + std::to_string(n) +
              " frames";
    }
    std::printf("  splits     %s\n", line.c_str());
  }
  if (frames == 0) return;

  // Ego motion and commands.
  std::vector<double> speeds;
  std::array<size_t, 3> commands{};
  std::map<EgoSpeedSource, size_t> speed_sources;
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames) {
      speeds.push_back(f.ego_speed);
      ++commands[size_t(f.command)];
      ++speed_sources[f.ego_speed_source];
    }
  Stats sp = stats_of(speeds);
  std::printf("  ego speed  mean %.1f m/s (%.0f km/h), median %.1f, p95 %.1f, max %.1f m/s\n",
              sp.mean, sp.mean * 3.6, sp.p50, sp.p95, sp.max);
  // Real infos often lack the CAN bus: say where the speeds came from (docs/DATA.md).
  std::string sources;
  for (const auto& [source, count] : speed_sources)
    sources += (sources.empty() ? "" : ", ") + std::string(speed_source_name(source)) + " " +
               std::to_string(count);
  std::printf("  speed from %s frames\n", sources.c_str());
  std::printf("  commands  ");
  for (auto c : {DrivingCommand::GoStraight, DrivingCommand::TurnLeft, DrivingCommand::TurnRight})
    std::printf(" %s %.1f %%%s", std::string(command_name(c)).c_str(),
                percent(commands[size_t(c)], frames), c == DrivingCommand::TurnRight ? "\n" : ",");

  // Agents by class and status.
  constexpr int kStatuses = 8;
  std::array<std::array<size_t, kStatuses>, kNumAgentCategories> table{};
  size_t boxes = 0, no_velocity = 0, derived = 0, read = 0;
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames)
      for (const auto& a : f.agents) {
        ++table[size_t(a.category)][size_t(a.status)];
        ++boxes;
        no_velocity += !a.velocity_known;
        derived += a.status_derived;
        read += !a.status_derived && a.status != AgentStatus::None;
      }
  std::printf(
      "\n  agents: %zu boxes, %.1f per frame, %zu without a velocity (unknown in the info)\n",
      boxes, double(boxes) / double(frames), no_velocity);
  if (boxes) {
    // Infos without nuScenes attributes get statuses derived from class and velocity.
    std::printf("  statuses   %zu read from the info, %zu derived from class and velocity "
                "(docs/DATA.md), %zu none\n",
                read, derived, boxes - read - derived);
    std::array<bool, kStatuses> used{};
    for (const auto& row : table)
      for (int st = 0; st < kStatuses; ++st) used[size_t(st)] = used[size_t(st)] || row[size_t(st)];
    std::printf("  %-21s %8s", "class", "boxes");
    for (int st = 0; st < kStatuses; ++st)
      if (used[size_t(st)])
        std::printf(" %13s",
                    st == 0 ? "(no status)" : std::string(status_name(AgentStatus(st))).c_str());
    std::printf("\n");
    for (int c = 0; c < kNumAgentCategories; ++c) {
      const auto& row = table[size_t(c)];
      size_t n = std::accumulate(row.begin(), row.end(), size_t(0));
      if (!n) continue;
      std::printf("  %-21s %8zu", std::string(category_name(AgentCategory(c))).c_str(), n);
      for (int st = 0; st < kStatuses; ++st)
        if (used[size_t(st)]) std::printf(" %13zu", row[size_t(st)]);
      std::printf("\n");
    }
  }

  // Class histogram over frames spread evenly through the dataset.
  std::vector<std::pair<const Scene*, const Frame*>> all;
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames) all.emplace_back(&s, &f);
  size_t n = std::min(all.size(), size_t(std::max(sample_frames, 1)));
  std::array<uint64_t, kNumClasses> hist{};
  uint64_t lidar = 0, camera = 0, with_masks = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto& [scene, frame] = all[i * all.size() / n];
    OccupancyGrid g = read_labels_npz(frame_labels_path(root, *scene, *frame));
    ClassHistogram h = g.histogram();
    for (int c = 0; c < kNumClasses; ++c) hist[size_t(c)] += h[size_t(c)];
    if (g.has_lidar_mask() && g.has_camera_mask()) {
      ++with_masks;
      lidar += uint64_t(std::count(g.mask_lidar.begin(), g.mask_lidar.end(), uint8_t(1)));
      camera += uint64_t(std::count(g.mask_camera.begin(), g.mask_camera.end(), uint8_t(1)));
    }
  }
  std::printf("\n  classes over %zu of %zu frames (evenly spaced; --sample to change)\n", n,
              all.size());
  print_histogram(hist, n);
  if (with_masks)
    std::printf(
        "  masks      %.0f lidar-observed and %.0f camera-visible voxels per frame (%llu frames)\n",
        double(lidar) / double(with_masks), double(camera) / double(with_masks),
        (unsigned long long)with_masks);
}

void run_info(const InfoArgs& args) {
  if (args.realism) return run_realism(args);
  if (!args.against.empty()) throw Error("--against", "only goes with --realism");
  fs::path p(args.path);
  std::error_code ec;
  if (!fs::exists(p, ec)) throw Error(args.path, "no such file or folder");
  if (fs::is_regular_file(p, ec)) {
    if (p.filename() == kDatasetInfoFile)
      return info_dataset(p.parent_path().empty() ? "." : p.parent_path(), args.sample_frames);
    return info_frame(p);
  }
  if (fs::is_regular_file(p / kDatasetInfoFile, ec)) return info_dataset(p, args.sample_frames);
  if (fs::is_regular_file(p / "labels.npz", ec)) return info_frame(p / "labels.npz");
  if (fs::is_directory(p / "gts", ec))
    return info_dataset(p, args.sample_frames);  // names what is missing
  throw Error(args.path, std::string("neither a labels.npz frame nor a dataset folder (no ") +
                             kDatasetInfoFile + " or labels.npz inside)");
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Summarise an Occ3D frame or a dataset.\n"
      "  A frame (labels.npz, or the folder holding it): grid, class histogram with names and\n"
      "  percentages, LiDAR/camera mask counts.\n"
      "  A dataset (folder with gts/ and occ_infos.json): scenes, frames, splits, ego speed and\n"
      "  driving-command statistics, agents by class and status, and the class histogram over a\n"
      "  sample of frames.");
  cmd->add_option("path", args->path,
                  "labels.npz, a frame folder, a dataset folder or its occ_infos.json")
      ->required();
  cmd->add_option("--sample", args->sample_frames,
                  "dataset only: number of frames (evenly spaced) read for the class histogram")
      ->default_val(24)
      ->check(CLI::PositiveNumber);
  cmd->add_flag(
      "--realism", args->realism,
      "print realism statistics instead (occupied %, BEV pillars occupied, voxels buried in "
      "solids, layer holding most ground, class shares of occupied), over --sample frames");
  cmd->add_option(
      "--against", args->against,
      "with --realism: real frames to compare with (a labels.npz, its folder or a dataset)");
  cmd->callback([args] { run_info(*args); });
}

}  // namespace occ::app
