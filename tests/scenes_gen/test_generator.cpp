// World generator: determinism, physical plausibility of the traffic, visibility masks, and the
// variety the datasets need (all commands, classes and statuses).
#include <cmath>
#include <filesystem>
#include <set>

#include <unistd.h>

#include <gtest/gtest.h>

#include "analysis/realism.h"
#include "scenes/atomic_file.h"
#include "scenes/classes.h"
#include "scenes/error.h"
#include "scenes/gen/scene_builder.h"
#include "scenes/gen/sensors.h"
#include "scenes/generator.h"
#include "scenes/occ3d_io.h"

namespace fs = std::filesystem;
using namespace occ;
using namespace occ::gen;

namespace {

GeneratorOptions small_options(int frames, uint64_t seed = 3) {
  GeneratorOptions o;
  o.frames = frames;
  o.seed = seed;
  return o;
}

GeneratorOptions solid_options(int frames, uint64_t seed = 3) {
  GeneratorOptions o = small_options(frames, seed);
  o.labels = LabelMode::Solid;
  return o;
}

// Scenes built once and shared by the plausibility tests (about 0.3 s of CPU each). Traffic,
// layout and relief do not depend on the label mode; these skip the LiDAR accumulation.
const std::vector<SceneWorld>& worlds() {
  static const std::vector<SceneWorld> w = [] {
    std::vector<SceneWorld> v;
    for (int s = 0; s < 6; ++s) v.push_back(build_scene_world(solid_options(40), s));
    return v;
  }();
  return w;
}

// The same scenes with their accumulated LiDAR hits (the default labels; ~1 s of CPU each).
const std::vector<SceneWorld>& lidar_worlds() {
  static const std::vector<SceneWorld> w = [] {
    std::vector<SceneWorld> v;
    for (int s = 0; s < 6; ++s) v.push_back(build_scene_world(small_options(40), s));
    return v;
  }();
  return w;
}

OrientedBox ego_box(const SceneWorld& w, int f) {
  const AgentSample& e = w.traffic.ego.samples[size_t(f)];
  return {e.pos, e.yaw, kEgoLength / 2, kEgoWidth / 2};
}

bool on_ground(const WorldMap& map, const OrientedBox& b, double inset,
               const std::set<uint8_t>& allowed) {
  OrientedBox inner = b;
  inner.half_length = std::max(0.05, b.half_length - inset);
  inner.half_width = std::max(0.05, b.half_width - inset);
  if (!allowed.count(map.ground_at(b.center))) return false;
  for (const Vec2& c : inner.corners())
    if (!allowed.count(map.ground_at(c))) return false;
  return true;
}

std::string read_all(const fs::path& p) {
  return occ::read_file(p);
}

// Ground classes under a box's centre and inset corners, for failure messages.
std::string grounds(const WorldMap& map, const OrientedBox& b) {
  std::string out = std::to_string(map.ground_at(b.center));
  OrientedBox inner = b;  // corners 0.3 m inside, as the vehicle check uses
  inner.half_length = std::max(0.05, b.half_length - 0.3);
  inner.half_width = std::max(0.05, b.half_width - 0.3);
  for (const Vec2& c : inner.corners()) out += "," + std::to_string(map.ground_at(c));
  return out + " at (" + std::to_string(b.center.x()) + ", " + std::to_string(b.center.y()) + ")";
}

}  // namespace

TEST(GeneratorDeterminism, SameSeedSameBytesWhateverTheThreads) {
  const fs::path root = fs::temp_directory_path() / ("occ_gen_det_" + std::to_string(::getpid()));
  GeneratorOptions o = small_options(6, 11);
  o.scenes = 2;
  o.threads = 1;
  generate_dataset(o, root / "a");
  o.threads = 2;
  generate_dataset(o, root / "b");
  size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(root / "a")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), root / "a");
    ASSERT_TRUE(fs::exists(root / "b" / rel)) << rel;
    EXPECT_EQ(read_all(e.path()), read_all(root / "b" / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, size_t(2 * 6 + 1));  // 12 labels.npz + occ_infos.json

  // A different seed gives a different world.
  o.seed = 12;
  o.scenes = 1;
  generate_dataset(o, root / "c");
  const Dataset a = read_dataset(root / "a"), c = read_dataset(root / "c");
  EXPECT_NE(read_all(frame_labels_path(root / "a", a.scenes[0], a.scenes[0].frames[0])),
            read_all(frame_labels_path(root / "c", c.scenes[0], c.scenes[0].frames[0])));
  fs::remove_all(root);
}

TEST(GeneratorDeterminism, WrittenDatasetReadsBack) {
  const fs::path root = fs::temp_directory_path() / ("occ_gen_rt_" + std::to_string(::getpid()));
  GeneratorOptions o = small_options(4, 5);
  o.scenes = 3;
  o.val_ratio = 0.34;
  const Dataset written = generate_dataset(o, root);
  const Dataset read = read_dataset(root);
  ASSERT_EQ(read.scenes.size(), 3u);
  EXPECT_EQ(read.splits.at("val").size(), 1u);
  EXPECT_EQ(read.splits.at("train").size(), 2u);
  const GeneratedScene mem = generate_scene(o, 1);
  const Scene& s = read.scenes[1];
  ASSERT_EQ(s.frames.size(), 4u);
  for (size_t f = 0; f < 4; ++f) {
    EXPECT_EQ(s.frames[f].token, mem.scene.frames[f].token);
    const OccupancyGrid g = read_labels_npz(frame_labels_path(root, s, s.frames[f]));
    EXPECT_EQ(g.semantics, mem.grids[f].semantics);
    EXPECT_EQ(g.mask_lidar, mem.grids[f].mask_lidar);
    EXPECT_EQ(g.mask_camera, mem.grids[f].mask_camera);
    EXPECT_EQ(s.frames[f].agents.size(), mem.scene.frames[f].agents.size());
  }
  fs::remove_all(root);
}

TEST(GeneratorOptionsTest, BadOptionsAreErrors) {
  GeneratorOptions o;
  o.scenes = 0;
  EXPECT_THROW(o.validate(), occ::Error);
  o = GeneratorOptions{};
  o.val_ratio = 1.5;
  EXPECT_THROW(o.validate(), occ::Error);
  o = GeneratorOptions{};
  o.scene_prefix = "a/b";
  EXPECT_THROW(o.validate(), occ::Error);
  EXPECT_NO_THROW(GeneratorOptions{}.validate());
}

TEST(GeneratorPlausibility, AgentsNeverOverlapEachOtherOrTheEgo) {
  for (const SceneWorld& w : worlds()) {
    const auto& agents = w.traffic.agents;
    for (size_t f = 0; f < w.traffic.ego.samples.size(); ++f) {
      std::vector<OrientedBox> boxes;
      for (const AgentTrack& t : agents) {
        const AgentSample& s = t.samples[f];
        boxes.push_back({s.pos, s.yaw, t.size.x() / 2, t.size.y() / 2});
      }
      const OrientedBox ego = ego_box(w, int(f));
      for (size_t i = 0; i < boxes.size(); ++i) {
        ASSERT_FALSE(boxes[i].overlaps(ego, -0.02))
            << "agent " << agents[i].track_id << " hits the ego at frame " << f;
        for (size_t j = i + 1; j < boxes.size(); ++j)
          ASSERT_FALSE(boxes[i].overlaps(boxes[j], -0.02))
              << "agents " << agents[i].track_id << " and " << agents[j].track_id
              << " overlap at frame " << f;
      }
    }
  }
}

TEST(GeneratorPlausibility, AgentsStandOnDrivableOrWalkableGround) {
  const uint8_t road = uint8_t(OccClass::DriveableSurface), walk = uint8_t(OccClass::Sidewalk),
                flat = uint8_t(OccClass::OtherFlat), terrain = uint8_t(OccClass::Terrain);
  for (const SceneWorld& w : worlds()) {
    for (size_t f = 0; f < w.traffic.ego.samples.size(); ++f) {
      ASSERT_TRUE(on_ground(w.map, ego_box(w, int(f)), 0.3, {road}))
          << "ego off the road at frame " << f;
      for (const AgentTrack& t : w.traffic.agents) {
        const AgentSample& s = t.samples[f];
        const OrientedBox b{s.pos, s.yaw, t.size.x() / 2, t.size.y() / 2};
        bool mapped = true;  // skip boxes reaching beyond the rasterised area
        for (const Vec2& c : b.corners()) mapped = mapped && w.map.region().contains(c, -0.5);
        if (!mapped) continue;
        const bool walker =
            t.category == AgentCategory::Pedestrian || s.status == AgentStatus::WithoutRider;
        const bool site = s.status == AgentStatus::Parked || s.status == AgentStatus::Stopped ||
                          s.status == AgentStatus::None;
        if (walker) {
          // Centre on a sidewalk, crosswalk (road) or plaza; a corner may brush a lawn at a
          // street corner, never a building.
          EXPECT_TRUE(
              on_ground(w.map, OrientedBox{b.center, b.yaw, 0.05, 0.05}, 0, {walk, road, flat}) &&
              on_ground(w.map, b, 0.15, {walk, road, flat, terrain}))
              << "pedestrian/cycle " << t.track_id << " frame " << f << " ground "
              << grounds(w.map, b);
        } else if (s.status == AgentStatus::Moving || s.status == AgentStatus::WithRider) {
          EXPECT_TRUE(on_ground(w.map, b, 0.3, {road}))
              << category_name(t.category) << " " << t.track_id << " drives off the road at frame "
              << f << " ground " << grounds(w.map, b);
        } else if (site) {
          // Parked at the kerb, in road works, or inside a construction site: never in a building.
          EXPECT_TRUE(on_ground(w.map, b, 0.3, {road, walk, terrain, flat}))
              << category_name(t.category) << " " << t.track_id << " frame " << f;
        }
      }
    }
  }
}

TEST(GeneratorPlausibility, BoundedAccelerationYawRateAndNoTeleports) {
  const double dt = kStepSeconds;
  for (const SceneWorld& w : worlds()) {
    auto check = [&](const AgentTrack& t, double max_acc, bool ego) {
      const bool vehicle = is_vehicle(t.category) || ego;
      for (size_t f = 1; f < t.samples.size(); ++f) {
        const AgentSample &a = t.samples[f - 1], &b = t.samples[f];
        const double acc = (b.speed - a.speed) / dt;
        EXPECT_LE(std::abs(acc), max_acc) << (ego ? "ego" : std::string(category_name(t.category)))
                                          << " " << t.track_id << " frame " << f;
        const double moved = (b.pos - a.pos).norm();
        EXPECT_LE(moved, (std::max(a.speed, b.speed) + 0.5 * max_acc * dt) * dt + 0.05)
            << "track " << t.track_id << " jumps at " << f;
        if (vehicle && moved > 0.2) {
          const double yaw_rate = std::abs(wrap_angle(b.yaw - a.yaw)) / dt;
          EXPECT_LE(yaw_rate, 1.0) << "track " << t.track_id << " spins at frame " << f;
        }
      }
    };
    check(w.traffic.ego, 7.5, true);
    for (const AgentTrack& t : w.traffic.agents) check(t, 7.5, false);
  }
}

TEST(GeneratorVariety, CommandsClassesAndStatusesAllOccur) {
  std::set<DrivingCommand> commands;
  std::set<AgentCategory> categories;
  std::set<AgentStatus> statuses;
  const GeneratorOptions o = small_options(40);
  double moving = 0, frames = 0;
  for (size_t s = 0; s < worlds().size(); ++s) {
    for (int f = 0; f < 40; ++f) {
      const Frame fr = make_frame(worlds()[s], o, int(s), f);
      if (f + kFutureSteps < 40) commands.insert(fr.command);
      moving += fr.ego_speed > 1.0;
      frames += 1;
      for (const AgentBox& b : fr.agents) {
        categories.insert(b.category);
        statuses.insert(b.status);
        ASSERT_EQ(b.future.points.size(), size_t(kFutureSteps));
      }
      ASSERT_EQ(fr.ego_future.points.size(), size_t(kFutureSteps));
      EXPECT_EQ(fr.ego_future.valid[kFutureSteps - 1], f + kFutureSteps < 40);
    }
  }
  EXPECT_EQ(commands.size(), 3u) << "expected go straight, turn left and turn right";
  for (int c = 0; c < kNumAgentCategories; ++c)
    EXPECT_TRUE(categories.count(AgentCategory(c)))
        << "missing class " << category_name(AgentCategory(c));
  for (AgentStatus st :
       {AgentStatus::Moving, AgentStatus::Stopped, AgentStatus::Parked, AgentStatus::Standing,
        AgentStatus::NotStanding, AgentStatus::WithRider, AgentStatus::WithoutRider})
    EXPECT_TRUE(statuses.count(st)) << "missing status " << status_name(st);
  EXPECT_GT(moving / frames, 0.25) << "the ego should be driving a good part of the time";
}

TEST(GeneratorVariety, ClassDistributionLooksLikeOcc3D) {
  const GeneratorOptions o = small_options(40);
  ClassHistogram h{};
  for (size_t s = 0; s < lidar_worlds().size(); ++s)
    for (int f : {5, 25}) {
      const OccupancyGrid g = make_grid(lidar_worlds()[s], o, f);
      const ClassHistogram gh = g.histogram();
      for (int c = 0; c < kNumClasses; ++c) h[size_t(c)] += gh[size_t(c)];
    }
  uint64_t total = 0, occupied = 0;
  for (int c = 0; c < kNumClasses; ++c)
    total += h[size_t(c)], occupied += c == kFree ? 0 : h[size_t(c)];
  EXPECT_GT(double(h[kFree]) / double(total), 0.9);  // mostly free (real sample: 94 %)
  uint64_t background = 0, vehicles = 0;
  for (int c : {11, 13, 14, 15, 16}) background += h[size_t(c)];
  for (int c : {3, 4, 5, 9, 10}) vehicles += h[size_t(c)];
  EXPECT_GT(double(background) / double(occupied), 0.75);
  EXPECT_GT(double(vehicles) / double(occupied), 0.01);
  EXPECT_LT(double(vehicles) / double(occupied), 0.15);
  for (int c : {11, 13, 14, 15, 16}) EXPECT_GT(h[size_t(c)], 0u) << class_name(c);
}

// The default (LiDAR) labels fall in the ranges of real Occ3D frames (issue 14's table: 4.9-9.1 %
// occupied, 39-44 % of BEV pillars, 3.3-7.3 % enclosed, ground in layers 0-2; class shares of
// the Occ3D training set: driveable 32 %, vegetation 21 %, manmade 19 %, terrain 11 %, sidewalk
// 9 %, car 3 %), with margins for six scenes; and next to the real sample frame.
TEST(GeneratorRealism, LidarLabelsFallInTheRealRanges) {
  const GeneratorOptions o = small_options(40);
  std::vector<FrameRealism> frames;
  std::set<int> ground_layers;
  for (size_t s = 0; s < lidar_worlds().size(); ++s)
    for (int f : {5, 20, 35}) {
      frames.push_back(frame_realism(make_grid(lidar_worlds()[s], o, f)));
      ground_layers.insert(frames.back().ground_layer);
    }
  const RealismSummary g = summarise(frames);
  EXPECT_GT(g.occupied_pct.mean, 3.0);
  EXPECT_LT(g.occupied_pct.mean, 9.5);
  EXPECT_GT(g.pillars_pct.mean, 30.0);
  EXPECT_LT(g.pillars_pct.mean, 60.0);
  EXPECT_LT(g.enclosed_pct.mean, 7.5);  // surfaces, not solids
  EXPECT_GE(ground_layers.size(), 2u) << "the ground should not always lie in the same layer";
  for (int k : ground_layers) EXPECT_LE(k, 4) << "ground far above the ego's road";
  struct Range {
    OccClass c;
    double lo, hi;
  };
  for (const Range& r :
       {Range{OccClass::DriveableSurface, 15, 45}, Range{OccClass::Vegetation, 8, 35},
        Range{OccClass::Manmade, 8, 35}, Range{OccClass::Terrain, 3, 26},
        Range{OccClass::Sidewalk, 4, 20}, Range{OccClass::Car, 0.8, 8}}) {
    const double share = g.class_share_pct[uint8_t(r.c)];
    EXPECT_GE(share, r.lo) << class_name(uint8_t(r.c));
    EXPECT_LE(share, r.hi) << class_name(uint8_t(r.c));
  }
  const fs::path sample = fs::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
  ASSERT_TRUE(fs::exists(sample)) << "the real Occ3D sample is missing: " << sample;
  const RealismSummary real = summarise(realism_of_path(sample, 1));
  EXPECT_NEAR(g.pillars_pct.mean, real.pillars_pct.mean, 15.0);
  EXPECT_NEAR(g.occupied_pct.mean, real.occupied_pct.mean, 3.0);
}

// Solid labels stay a solid world: ground wherever the relief keeps it inside the grid, filled
// objects; LiDAR labels of the same frame are surfaces with holes.
TEST(GeneratorRealism, SolidLabelsAreSolid) {
  GeneratorOptions o = small_options(40);
  o.labels = LabelMode::Solid;
  for (size_t s = 0; s < 3; ++s) {
    const FrameRealism r = frame_realism(make_grid(worlds()[s], o, 10));
    const FrameRealism l = frame_realism(make_grid(lidar_worlds()[s], small_options(40), 10));
    EXPECT_GT(r.pillars_pct, l.pillars_pct + 10) << "scene " << s;
    EXPECT_GT(r.occupied_pct, l.occupied_pct) << "scene " << s;
  }
}

// Agents' hits are accumulated in their box frames: at every keyframe every voxel of an
// agent-only class lies in a box of that class from the frame's annotations (centre, size, yaw
// and the relief-dependent height), and every visible car near the ego has some hits.
TEST(GeneratorRealism, AgentHitsFollowTheirBoxes) {
  const GeneratorOptions o = small_options(40);
  size_t voxels = 0, cars_near = 0, cars_hit = 0;
  for (size_t s = 0; s < 3; ++s)
    for (int f : {3, 21, 39}) {
      const Frame fr = make_frame(lidar_worlds()[s], o, int(s), f);
      const OccupancyGrid g = make_grid(lidar_worlds()[s], o, f);
      const GridSpec& sp = g.spec;
      auto inside = [&](const AgentBox& b, const Eigen::Vector3f& p, double grow) {
        const double c = std::cos(b.yaw_ego), sn = std::sin(b.yaw_ego);
        const double dx = p.x() - b.center_ego.x(), dy = p.y() - b.center_ego.y();
        return std::abs(c * dx + sn * dy) <= b.size.x() / 2 + grow &&
               std::abs(-sn * dx + c * dy) <= b.size.y() / 2 + grow &&
               std::abs(p.z() - b.center_ego.z()) <= b.size.z() / 2 + grow;
      };
      for (int i = 0; i < sp.nx; ++i)
        for (int j = 0; j < sp.ny; ++j)
          for (int k = 0; k < sp.nz; ++k) {
            const uint8_t c = g.at(i, j, k);
            if (c < 2 || c > 10) continue;
            ++voxels;
            bool found = false;
            for (const AgentBox& b : fr.agents)
              found = found || (category_occ_class(b.category) == c &&
                                inside(b, sp.voxel_center(i, j, k), 0.36));
            ASSERT_TRUE(found) << class_name(c) << " voxel (" << i << ", " << j << ", " << k
                               << ") outside every box, scene " << s << " frame " << f;
          }
      for (const AgentBox& b : fr.agents) {
        if (b.category != AgentCategory::Car || b.center_ego.head<2>().norm() > 15) continue;
        ++cars_near;
        bool hit = false;
        for (int i = 0; i < sp.nx && !hit; ++i)
          for (int j = 0; j < sp.ny && !hit; ++j)
            for (int k = 0; k < sp.nz && !hit; ++k)
              hit = g.at(i, j, k) == uint8_t(OccClass::Car) &&
                    inside(b, sp.voxel_center(i, j, k), 0.36);
        cars_hit += hit;
      }
    }
  EXPECT_GT(voxels, 500u);
  ASSERT_GT(cars_near, 3u);
  EXPECT_GE(double(cars_hit) / double(cars_near), 0.8);
}

TEST(GeneratorRealism, TerrainIsFlatByDefaultAndVariesWhenDrawn) {
  const Terrain flat;
  EXPECT_EQ(flat.base_at(Vec2(100, -50)), 0.0);
  EXPECT_EQ(flat.ego_ground_lift(), 0.0);
  double spread = 0;
  std::set<int> lifts;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    Rng rng(seed);
    const Terrain t = Terrain::random(rng);
    spread = std::max(spread, std::abs(t.base_at(Vec2(40, 0)) - t.base_at(Vec2(-40, 0))));
    lifts.insert(int(std::lround(t.ego_ground_lift() / 0.4)));
  }
  EXPECT_GT(spread, 1.0) << "some towns should have a grade";
  EXPECT_EQ(lifts.size(), 3u) << "the ego's road in layer 0, 1 or 2";
}

namespace {

// A free grid with ground and a manmade wall across x = 10 m (|y| <= 10 m, full height).
OccupancyGrid wall_grid() {
  OccupancyGrid g = OccupancyGrid::empty();
  for (int i = 0; i < g.spec.nx; ++i)
    for (int j = 0; j < g.spec.ny; ++j) g.at(i, j, 0) = uint8_t(OccClass::DriveableSurface);
  for (int j = 75; j < 125; ++j)
    for (int k = 0; k < 16; ++k) g.at(125, j, k) = uint8_t(OccClass::Manmade);  // x in [10, 10.4)
  return g;
}

// Whether any corner of voxel (i, j, k) lies inside camera `c`'s frustum.
bool in_frustum(const GridSpec& s, const CameraSpec& c, int i, int j, int k) {
  const double d2r = 3.14159265358979323846 / 180;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p =
        s.origin.cast<double>() + s.voxel_size * Eigen::Vector3d(i + (corner & 1),
                                                                 j + ((corner >> 1) & 1),
                                                                 k + ((corner >> 2) & 1));
    const Eigen::Vector3d d = p - c.position;
    const double cy = std::cos(c.yaw_deg * d2r), sy = std::sin(c.yaw_deg * d2r);
    const double fwd = cy * d.x() + sy * d.y(), left = -sy * d.x() + cy * d.y();
    if (fwd <= 0) continue;
    if (std::abs(left / fwd) <= std::tan(c.hfov_deg * d2r / 2) + 1e-6 &&
        std::abs(d.z() / fwd) <= std::tan(c.vfov_deg * d2r / 2) + 1e-6)
      return true;
  }
  return false;
}

}  // namespace

TEST(GeneratorMasks, CameraMaskIsEmptyBehindOccluders) {
  OccupancyGrid g = wall_grid();
  camera_mask(g, g.mask_camera);
  const GridSpec& s = g.spec;
  // The wall's near face and the free road in front of it are seen ...
  EXPECT_EQ(g.mask_camera[s.index(125, 100, 3)], 1);
  EXPECT_EQ(g.mask_camera[s.index(115, 100, 2)], 1);
  // ... the wall's back layer does not exist, and nothing behind the wall is visible.
  size_t behind = 0;
  for (int i = 127; i < s.nx; ++i)
    for (int j = 90; j < 110; ++j)
      for (int k = 0; k < s.nz; ++k) behind += g.mask_camera[s.index(i, j, k)];
  EXPECT_EQ(behind, 0u);
  // Beside the wall the view is open (x = 12 m, y = 20 m, just above the ground).
  EXPECT_EQ(g.mask_camera[s.index(130, 150, 1)], 1);
}

TEST(GeneratorMasks, CameraMaskOnlyInsideTheFrusta) {
  const SceneWorld& w = worlds()[0];
  const OccupancyGrid g = make_grid(w, solid_options(40), 12);
  const GridSpec& s = g.spec;
  auto rig = default_camera_rig();  // riding with the ground under the ego, as make_grid places it
  for (CameraSpec& c : rig) c.position.z() += ego_pose(w, 12).ground_z - kGroundZ;
  size_t visible = 0, outside = 0;
  for (int i = 0; i < s.nx; i += 2)
    for (int j = 0; j < s.ny; j += 2)
      for (int k = 0; k < s.nz; ++k) {
        if (!g.mask_camera[s.index(i, j, k)]) continue;
        ++visible;
        // A frustum's apex can cut through a voxel without containing any of its corners.
        bool inside = false;
        for (const CameraSpec& c : rig)
          inside = inside || (s.voxel_center(i, j, k).cast<double>() - c.position).norm() < 1.0;
        for (const CameraSpec& c : rig) inside = inside || in_frustum(s, c, i, j, k);
        outside += !inside;
      }
  EXPECT_GT(visible, 1000u);
  EXPECT_EQ(outside, 0u);
  // Straight above the cameras (outside every vertical field of view) nothing is seen.
  for (int k = 8; k < s.nz; ++k) EXPECT_EQ(g.mask_camera[s.index(100, 100, k)], 0) << "k " << k;
}

TEST(GeneratorMasks, LidarMaskIsSane) {
  OccupancyGrid wall = wall_grid();
  lidar_mask(wall, wall.mask_lidar);
  const GridSpec& s = wall.spec;
  size_t behind = 0;
  for (int i = 127; i < s.nx; ++i)
    for (int j = 90; j < 110; ++j)
      for (int k = 0; k < s.nz; ++k) behind += wall.mask_lidar[s.index(i, j, k)];
  EXPECT_EQ(behind, 0u);
  EXPECT_EQ(wall.mask_lidar[s.index(125, 100, 3)], 1);

  const OccupancyGrid g = make_grid(lidar_worlds()[1], small_options(40), 8);
  size_t observed = 0;
  for (uint8_t m : g.mask_lidar) observed += m;
  const double share = double(observed) / double(s.count());
  EXPECT_GT(share, 0.05);
  EXPECT_LT(share, 0.9);
  // Above the sensor, beyond its +10.67 degree upper beam, nothing is observed.
  for (int k = 10; k < s.nz; ++k) EXPECT_EQ(g.mask_lidar[s.index(102, 100, k)], 0) << "k " << k;
  // Rays stop at the first occupied voxel: LiDAR never sees the inside of a solid, so of two
  // stacked occupied ground+sidewalk voxels under open sky only the top one can be observed.
  size_t occupied_seen = 0, buried_seen = 0;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) {
        const size_t at = s.index(i, j, k);
        if (g.semantics[at] == kFree || !g.mask_lidar[at]) continue;
        ++occupied_seen;
        bool enclosed = true;  // all six neighbours occupied
        const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (const auto& o : d) {
          const int a = i + o[0], b = j + o[1], c = k + o[2];
          if (!s.contains(a, b, c) || g.semantics[s.index(a, b, c)] == kFree) enclosed = false;
        }
        buried_seen += enclosed;
      }
  EXPECT_GT(occupied_seen, 2000u);
  EXPECT_EQ(buried_seen, 0u);
}
