#include "synthetic_world.h"

#include <atomic>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include <unistd.h>

#include "scenes/classes.h"
#include "scenes/occ3d_io.h"

namespace occ::testing {
namespace {

constexpr double kParkedX = 30.0, kParkedY = 5.0;  // parked car, global
constexpr double kCarY = -3.5;                     // moving car's lane
constexpr double kCarX0 = 8.0;                     // moving car's x at t = 0

Eigen::Isometry3d ego_pose(int f, const SyntheticWorldOptions& o) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double s = o.ego_speed * f * kStepSeconds;
  T.translation() = Eigen::Vector3d(s * std::cos(o.ego_yaw), s * std::sin(o.ego_yaw), 0);
  T.linear() = Eigen::AngleAxisd(o.ego_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

// World label at a global point (x along the road, y across, z up); 17 = free.
uint8_t world_label(double x, double y, double z, double t, const SyntheticWorldOptions& o,
                    const Eigen::Isometry3d& road_to_global) {
  // The road runs along the ego's heading; express the point in road coordinates.
  const Eigen::Vector3d p = road_to_global.inverse() * Eigen::Vector3d(x, y, z);
  x = p.x();
  y = p.y();
  z = p.z();
  auto in_box = [&](double cx, double cy, double l, double w, double h) {
    return std::abs(x - cx) <= l / 2 && std::abs(y - cy) <= w / 2 && z >= -0.2 && z <= h;
  };
  if (in_box(kParkedX, kParkedY, 4.4, 1.9, 1.6)) return uint8_t(OccClass::Car);
  if (in_box(kCarX0 + o.car_speed * t, kCarY, 4.6, 1.9, 1.6)) return uint8_t(OccClass::Car);
  // Everything below varies along the road without a period, so a copied frame drifts out of
  // alignment the further the ego has driven.
  auto hash = [](long v) {
    uint64_t h = uint64_t(v) * 0x9E3779B97F4A7C15ull;
    h ^= h >> 29;
    return h * 0xBF58476D1CE4E5B9ull >> 40;
  };
  if (z < -0.2) {
    if (std::abs(y) < 8)
      return hash(long(std::floor(x / 5))) % 4 == 0 ? uint8_t(OccClass::OtherFlat)
                                                    : uint8_t(OccClass::DriveableSurface);
    return std::abs(y) < 11 ? uint8_t(OccClass::Sidewalk) : uint8_t(OccClass::Terrain);
  }
  const long block = long(std::floor(x / 7));
  const uint64_t hb = hash(block * 2 + (y > 0));
  if (std::abs(y) > 14 && std::abs(y) < 22 && hb % 3 != 0 && z < 1.5 + double(hb % 5))
    return uint8_t(OccClass::Manmade);
  const double tree_x = block * 7 + 1.0 + double(hb % 5);
  if (std::abs(std::abs(y) - 9.5) < 0.8 && std::abs(x - tree_x) < 0.8 && z < 3.5 && hb % 2 == 0)
    return uint8_t(OccClass::Vegetation);
  return kFree;
}

}  // namespace

Scene synthetic_scene(const std::string& name, const SyntheticWorldOptions& o) {
  Scene s;
  s.name = name;
  const Eigen::Isometry3d road = ego_pose(0, o);
  for (int f = 0; f < o.frames; ++f) {
    Frame fr;
    fr.token = name + "_f" + std::to_string(f);
    fr.timestamp = f * kStepSeconds;
    fr.ego_to_global = ego_pose(f, o);
    fr.ego_speed = o.ego_speed;
    const Eigen::Isometry3d global_to_ego = fr.ego_to_global.inverse();
    const double yaw_in_ego = -o.ego_yaw + o.ego_yaw;  // the road is parallel to the ego
    auto agent = [&](int id, double gx, double gy, double vx, double l, double w, AgentStatus st) {
      AgentBox a;
      a.track_id = id;
      a.category = AgentCategory::Car;
      a.status = st;
      const Eigen::Vector3d g = road * Eigen::Vector3d(gx, gy, 0.7);
      a.center_ego = global_to_ego * g;
      a.size = Eigen::Vector3d(l, w, 1.8);
      a.yaw_ego = yaw_in_ego;
      a.velocity_ego = Eigen::Vector2d(vx, 0);  // world velocity in ego axes (road || ego)
      fr.agents.push_back(a);
    };
    agent(1, kParkedX, kParkedY, 0, 4.4, 1.9, AgentStatus::Parked);
    agent(2, kCarX0 + o.car_speed * fr.timestamp, kCarY, o.car_speed, 4.6, 1.9,
          AgentStatus::Moving);
    fr.ego_future.frame = CoordFrame::Ego;
    for (int t = 0; t < kFutureSteps; ++t) {
      fr.ego_future.points.emplace_back(o.ego_speed * (t + 1) * kStepSeconds, 0.0);
      fr.ego_future.valid.push_back(f + t + 1 < o.frames);
    }
    s.frames.push_back(fr);
  }
  return s;
}

OccupancyGrid synthetic_grid(const Scene& scene, int f, const SyntheticWorldOptions& o) {
  OccupancyGrid g = OccupancyGrid::empty();
  const Frame& fr = scene.frames[size_t(f)];
  const Eigen::Isometry3d road = ego_pose(0, o);
  const GridSpec& s = g.spec;
  if (o.with_masks) {
    g.mask_camera.assign(s.count(), 0);
    g.mask_lidar.assign(s.count(), 1);
  }
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) {
        const Eigen::Vector3d p = fr.ego_to_global * s.voxel_center(i, j, k).cast<double>();
        const size_t idx = s.index(i, j, k);
        g.semantics[idx] = world_label(p.x(), p.y(), p.z(), fr.timestamp, o, road);
        if (o.with_masks) {
          const Eigen::Vector3f c = s.voxel_center(i, j, k);
          g.mask_camera[idx] = (c.x() > -5 && std::abs(c.y()) < 30) ? 1 : 0;
        }
      }
  return g;
}

Dataset write_synthetic_dataset(const std::filesystem::path& root, int scenes,
                                const SyntheticWorldOptions& o) {
  Dataset d;
  d.root = root.string();
  for (int i = 0; i < scenes; ++i) {
    Scene s = synthetic_scene("scene-" + std::to_string(1000 + i), o);
    for (int f = 0; f < int(s.frames.size()); ++f)
      write_labels_npz(frame_labels_path(root, s, s.frames[size_t(f)]), synthetic_grid(s, f, o));
    d.splits["val"].push_back(s.name);
    d.scenes.push_back(std::move(s));
  }
  write_dataset_info(d, root);
  return read_dataset(root);
}

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("occ-analysis-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace occ::testing
