// Scenes IO speed: reading and writing Occ3D frames (labels.npz) and the dataset info JSON.
// Run: build-io/bin/bench_scenes_io (figures in docs/PERFORMANCE.md, "Scenes: IO").
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <benchmark/benchmark.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

const fs::path kSample = fs::path(OCC_SHARED_DIR) / "data" / "occ3d_sample" / "labels.npz";

fs::path scratch_dir() {
  fs::path d = fs::temp_directory_path() / ("occ-bench-io-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// The whole frame: open the zip, inflate three members, parse headers, check labels and masks.
void BM_ReadLabelsNpz(benchmark::State& state) {
  for (auto _ : state) {
    OccupancyGrid g = read_labels_npz(kSample);
    benchmark::DoNotOptimize(g.semantics.data());
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * 3 * 640000);
}
BENCHMARK(BM_ReadLabelsNpz)->Unit(benchmark::kMillisecond);

void BM_WriteLabelsNpz(benchmark::State& state) {
  OccupancyGrid g = read_labels_npz(kSample);
  fs::path out = scratch_dir() / "labels.npz";
  for (auto _ : state) write_labels_npz(out, g);
  fs::remove_all(out.parent_path());
}
BENCHMARK(BM_WriteLabelsNpz)->Unit(benchmark::kMillisecond);

void BM_ParseNpyHeaderAndCopy(benchmark::State& state) {
  std::vector<uint8_t> bytes =
      serialize_npy(make_u8_array({200, 200, 16}, std::vector<uint8_t>(640000, 17)));
  for (auto _ : state) {
    NpyArray a = parse_npy(bytes.data(), bytes.size(), "bench");
    benchmark::DoNotOptimize(a.data.data());
  }
}
BENCHMARK(BM_ParseNpyHeaderAndCopy)->Unit(benchmark::kMicrosecond);

// A dataset of `scenes` x 40 frames with 30 agents each (nuScenes has 850 scenes).
Dataset synthetic_dataset(int scenes) {
  Dataset ds;
  for (int s = 0; s < scenes; ++s) {
    Scene scene;
    scene.name = "scene-" + std::to_string(s);
    for (int i = 0; i < 40; ++i) {
      Frame f;
      f.token = "t" + std::to_string(s) + "_" + std::to_string(i);
      f.timestamp = 0.5 * i;
      f.ego_to_global.translate(Eigen::Vector3d(0.37 * i, 1.3 * s, 0.0));
      f.ego_speed = 7.123;
      f.ego_future =
          Trajectory::from_offsets(std::vector<Eigen::Vector2d>(6, {3.21, 0.05}), CoordFrame::Ego);
      for (int k = 0; k < 30; ++k) {
        AgentBox a;
        a.track_id = k;
        a.center_ego = Eigen::Vector3d(k * 1.7 - 20, k * 0.9 - 10, 0.8);
        a.size = Eigen::Vector3d(4.5, 1.9, 1.6);
        a.yaw_ego = 0.01 * k;
        a.velocity_ego = Eigen::Vector2d(5.5, 0.1);
        a.future = Trajectory::from_offsets(std::vector<Eigen::Vector2d>(6, {2.75, 0.05}),
                                            CoordFrame::Ego);
        f.agents.push_back(a);
      }
      scene.frames.push_back(f);
    }
    ds.scenes.push_back(scene);
    ds.splits["train"].push_back(scene.name);
  }
  return ds;
}

void BM_WriteDatasetInfo(benchmark::State& state) {
  Dataset ds = synthetic_dataset(int(state.range(0)));
  fs::path root = scratch_dir();
  for (auto _ : state) write_dataset_info(ds, root);
  state.counters["MB"] = double(fs::file_size(root / kDatasetInfoFile)) / 1e6;
  fs::remove_all(root);
}
BENCHMARK(BM_WriteDatasetInfo)->Arg(85)->Unit(benchmark::kMillisecond)->Iterations(2);

// Empty placeholder labels.npz files for every frame, so read_dataset's existence check passes.
void touch_frames(const fs::path& root, const Dataset& ds) {
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames) {
      fs::path p = frame_labels_path(root, s, f);
      fs::create_directories(p.parent_path());
      std::ofstream(p).put('\0');
    }
}

// Reading includes the check that every frame exists on disk (empty placeholder files here).
// read_dataset converts the scenes on all cores: the CPU column is the whole process's, the time
// column wall time.
// 850 scenes is nuScenes' trainval (34,000 frames, ~230 MB in our dialect).
void BM_ReadDataset(benchmark::State& state) {
  Dataset ds = synthetic_dataset(int(state.range(0)));
  fs::path root = scratch_dir();
  write_dataset_info(ds, root);
  touch_frames(root, ds);
  for (auto _ : state) {
    Dataset back = read_dataset(root);
    benchmark::DoNotOptimize(back.scenes.data());
    state.PauseTiming();  // freeing the dataset is not opening it
    Dataset().scenes.swap(back.scenes);
    state.ResumeTiming();
  }
  state.counters["MB"] = double(fs::file_size(root / kDatasetInfoFile)) / 1e6;
  fs::remove_all(root);
}
BENCHMARK(BM_ReadDataset)
    ->Arg(85)
    ->Arg(850)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// The same dataset in the VAD/OccWorld dialect as scripts/convert_nuscenes_infos.py writes it:
// LiDAR-frame fields copied from the pickle at full float64 precision (17 significant digits,
// like Python's json), 32-character tokens, an 18-value can_bus; what a converted real nuScenes
// info file looks like.
void BM_ReadVadInfos(benchmark::State& state) {
  const int scenes = int(state.range(0));
  Dataset ds = synthetic_dataset(scenes);
  fs::path root = scratch_dir();
  {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    auto token = [&rng](const std::string& prefix) {
      char hex[40];
      std::snprintf(hex, sizeof hex, "%08x%08x%08x%08x", unsigned(rng()), unsigned(rng()),
                    unsigned(rng()), unsigned(rng()));
      return prefix + hex;
    };
    std::string text = "{\"format\":\"occ-infos\",\"version\":1,\"box_format\":\"wlh_second\",";
    text += "\"splits\":{\"train\":[";
    for (int s = 0; s < scenes; ++s) text += (s ? ",\"" : "\"") + ds.scenes[size_t(s)].name + "\"";
    text += "]},\"scenes\":[";
    for (int s = 0; s < scenes; ++s) {
      Scene& scene = ds.scenes[size_t(s)];
      nlohmann::json frames = nlohmann::json::array();
      for (size_t i = 0; i < scene.frames.size(); ++i) {
        const size_t n = scene.frames[i].agents.size();
        nlohmann::json boxes = nlohmann::json::array(), velo = nlohmann::json::array(),
                       fut = nlohmann::json::array(), masks = nlohmann::json::array(),
                       names = nlohmann::json::array(), inst = nlohmann::json::array();
        for (size_t k = 0; k < n; ++k) {
          boxes.push_back({20 * u(rng), 20 * u(rng), -1 + u(rng), 1.9 + 0.1 * u(rng),
                           4.5 + 0.2 * u(rng), 1.6 + 0.1 * u(rng), 3 * u(rng)});
          velo.push_back({5 * u(rng), 5 * u(rng)});
          nlohmann::json f = nlohmann::json::array();
          for (int t = 0; t < 12; ++t) f.push_back(2 * u(rng));
          fut.push_back(f);
          masks.push_back({1.0, 1.0, 1.0, 1.0, 1.0, 1.0});
          names.push_back("car");
          inst.push_back(token("") + std::to_string(k));
        }
        nlohmann::json traj = nlohmann::json::array();
        for (int t = 0; t < 6; ++t) traj.push_back({0.1 * u(rng), 3 + u(rng)});
        nlohmann::json can = nlohmann::json::array();
        for (int c = 0; c < 18; ++c) can.push_back(10 * u(rng));
        // The token ends in 32 random hex digits like nuScenes', and the placeholder frames
        // (touch_frames) follow it.
        Frame& frame = ds.scenes[size_t(s)].frames[i];
        frame.token = token(frame.token + "_");
        frames.push_back(
            {{"token", frame.token},
             {"timestamp_us", int64_t(1533151603547590) + int64_t(i) * 500000},
             {"ego2global_translation", {411 + 300 * u(rng), 1180 + 300 * u(rng), 0.0}},
             {"ego2global_rotation", {0.57, -0.0016, 0.0114, -0.8201}},
             {"lidar2ego_translation", {0.985793, 0.0, 1.84019}},
             {"lidar2ego_rotation", {0.706749, -0.0153, 0.0173, -0.7070}},
             {"gt_ego_fut_trajs", traj},
             {"gt_ego_fut_masks", {1.0, 1.0, 1.0, 1.0, 1.0, 1.0}},
             {"gt_ego_fut_cmd", {0.0, 0.0, 1.0}},
             {"gt_boxes", boxes},
             {"gt_names", names},
             {"gt_velocity", velo},
             {"gt_agent_fut_trajs", fut},
             {"gt_agent_fut_masks", masks},
             {"gt_ins_tokens", inst},
             {"can_bus", can}});
      }
      text += std::string(s ? "," : "") + "{\"name\":\"" + scene.name +
              "\",\"frames\":" + frames.dump() + "}";
    }
    text += "]}\n";
    write_text_atomic(root / kDatasetInfoFile, text);
  }
  touch_frames(root, ds);
  for (auto _ : state) {
    Dataset back = read_dataset(root);
    benchmark::DoNotOptimize(back.scenes.data());
    state.PauseTiming();  // freeing the dataset is not opening it
    Dataset().scenes.swap(back.scenes);
    state.ResumeTiming();
  }
  state.counters["MB"] = double(fs::file_size(root / kDatasetInfoFile)) / 1e6;
  fs::remove_all(root);
}
BENCHMARK(BM_ReadVadInfos)
    ->Arg(850)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
}  // namespace occ

BENCHMARK_MAIN();
