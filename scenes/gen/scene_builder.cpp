#include "scenes/gen/scene_builder.h"

#include <cmath>
#include <cstdio>

#include "scenes/gen/sensors.h"

namespace occ::gen {
namespace {

constexpr double kEgoOriginBehindCentre = 0.5;
constexpr double kAgentRange = 50.0;  // boxes within +-50 m of the ego are annotated
constexpr double kMaxEgoSpeed = 13.5;

Region grown(const Region& r, double m) {
  return {r.min - Vec2(m, m), r.max + Vec2(m, m)};
}

}  // namespace

std::string scene_name(const GeneratorOptions& options, int scene_index) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%04d", scene_index);
  return options.scene_prefix + buf;
}

std::string frame_token(uint64_t seed, int scene_index, int f) {
  const uint64_t a = mix_seed(seed, uint64_t(scene_index) * 4096 + uint64_t(f));
  const uint64_t b = mix_seed(a, 0x70CE);
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%016llx%016llx", (unsigned long long)a, (unsigned long long)b);
  return buf;
}

SceneWorld build_scene_world(const GeneratorOptions& options, int scene_index) {
  SceneWorld w;
  Rng rng(mix_seed(options.seed, uint64_t(scene_index)));
  Rng net_rng = rng.fork(1), plan_rng = rng.fork(2), layout_rng = rng.fork(3),
      traffic_rng = rng.fork(4);
  Rng terrain_rng = rng.fork(5), style_rng = rng.fork(6);
  const TownStyle style = TownStyle::random(style_rng);

  // Step 1: roads, and the ego's route far enough for the whole scene at full speed.
  w.net = build_road_network(net_rng);
  TrafficOptions topt;
  topt.vehicle_density = options.vehicle_density;
  topt.pedestrian_density = options.pedestrian_density;
  // Parked-car rows differ between towns too (from sparse to nearly full kerbs).
  topt.parked_density = options.parked_density * style_rng.uniform(0.6, 1.25);
  const double reach = (options.frames * kStepSeconds + topt.warmup_seconds) * kMaxEgoSpeed + 20;
  const EgoPlan plan = plan_ego(w.net, plan_rng, reach);

  // Step 2: static objects around the route, then traffic, then the map of what was visited.
  Region planned;
  planned.min = planned.max = plan.route.points()[0];
  for (const Vec2& p : plan.route.points())
    planned.min = planned.min.cwiseMin(p), planned.max = planned.max.cwiseMax(p);
  w.statics = build_static_world(w.net, grown(planned, 62), layout_rng, style);
  w.traffic = simulate_traffic(w.net, w.statics, plan, options.frames, traffic_rng, topt);
  // The grid's corners reach 40 sqrt(2) = 56.6 m from the ego; in LiDAR mode sweeps between
  // keyframes also see walls up to their range beyond that.
  w.terrain = Terrain::random(terrain_rng);
  const bool lidar = options.labels == LabelMode::Lidar;
  w.map = rasterise_world(w.net, w.statics, grown(w.traffic.visited, lidar ? 64 : 58), w.terrain);
  if (lidar) {
    paint_columns(w.map, w.statics.columns);
    std::vector<EgoPose2> poses;
    for (int f = 0; f < options.frames; ++f) poses.push_back(ego_pose(w, f));
    SweepLidarOptions so;
    so.beams = options.lidar_beams;
    so.interleave = options.sweep_interleave;
    w.hits = accumulate_hits(w.map, w.traffic, poses, so);
  }
  return w;
}

EgoPose2 ego_pose(const SceneWorld& world, int f) {
  const AgentSample& s = world.traffic.ego.samples[size_t(f)];
  EgoPose2 p;
  p.pos = s.pos - direction(s.yaw) * kEgoOriginBehindCentre;
  p.yaw = s.yaw;
  p.ground = world.map.height_at(p.pos);
  p.ground_z = kGroundZ + world.terrain.ego_ground_lift();
  return p;
}

std::vector<SolidBox> agent_boxes(const SceneWorld& world, int f) {
  std::vector<SolidBox> out;
  out.reserve(world.traffic.agents.size());
  for (const AgentTrack& t : world.traffic.agents) {
    const AgentSample& s = t.samples[size_t(f)];
    out.push_back({OrientedBox{s.pos, s.yaw, t.size.x() / 2, t.size.y() / 2}, t.size.z(),
                   uint8_t(category_occ_class(t.category)), world.map.height_at(s.pos)});
  }
  return out;
}

Frame make_frame(const SceneWorld& world, const GeneratorOptions& options, int scene_index, int f) {
  const int frames = int(world.traffic.ego.samples.size());
  const EgoPose2 ego = ego_pose(world, f);
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  auto rotate_in = [&](const Vec2& v) {
    return Vec2(c * v.x() + s * v.y(), -s * v.x() + c * v.y());
  };

  Frame fr;
  fr.token = frame_token(options.seed, scene_index, f);
  fr.timestamp = f * kStepSeconds;
  fr.ego_to_global = Eigen::Isometry3d::Identity();
  // The ego origin lies -ground_z above the ground under it.
  fr.ego_to_global.translate(Eigen::Vector3d(ego.pos.x(), ego.pos.y(), ego.ground - ego.ground_z));
  fr.ego_to_global.rotate(Eigen::AngleAxisd(ego.yaw, Eigen::Vector3d::UnitZ()));
  fr.ego_speed = world.traffic.ego.samples[size_t(f)].speed;

  // Ego future: cumulative positions of the ego origin in this frame; invalid past the scene.
  fr.ego_future.frame = CoordFrame::Ego;
  Vec2 last = Vec2::Zero();
  for (int t = 1; t <= kFutureSteps; ++t) {
    const bool valid = f + t < frames;
    if (valid) last = ego.to_ego(ego_pose(world, f + t).pos);
    fr.ego_future.points.push_back(last);
    fr.ego_future.valid.push_back(valid);
  }
  fr.command = command_from_final_offset(last);

  for (const AgentTrack& t : world.traffic.agents) {
    const AgentSample& a = t.samples[size_t(f)];
    const Vec2 ce = ego.to_ego(a.pos);
    if (std::abs(ce.x()) > kAgentRange || std::abs(ce.y()) > kAgentRange) continue;
    AgentBox b;
    b.track_id = t.track_id;
    b.category = t.category;
    b.status = a.status;
    b.center_ego =
        Eigen::Vector3d(ce.x(), ce.y(), ego.to_ego_z(world.map.height_at(a.pos)) + t.size.z() / 2);
    b.size = t.size;
    b.yaw_ego = wrap_angle(a.yaw - ego.yaw);
    b.velocity_ego = rotate_in(a.velocity);
    b.future.frame = CoordFrame::Ego;
    Vec2 lp = ce;
    for (int k = 1; k <= kFutureSteps; ++k) {
      const bool valid = f + k < frames;
      if (valid) lp = ego.to_ego(t.samples[size_t(f + k)].pos);
      b.future.points.push_back(lp);
      b.future.valid.push_back(valid);
    }
    fr.agents.push_back(std::move(b));
  }
  return fr;
}

OccupancyGrid make_grid(const SceneWorld& world, const GeneratorOptions& options, int f) {
  const EgoPose2 ego = ego_pose(world, f);
  OccupancyGrid grid =
      options.labels == LabelMode::Lidar
          ? voxelise_hits(world.hits, agent_boxes(world, f), ego)
          : voxelise_frame(world.map, world.statics.columns, agent_boxes(world, f), ego);
  // Sensors ride with the ground under the ego (their defaults assume it at kGroundZ).
  const double lift = ego.ground_z - kGroundZ;
  if (options.lidar_mask) {
    LidarOptions lo;
    lo.beams = options.lidar_beams;
    lo.position.z() += lift;
    lo.ground_z += lift;
    lidar_mask(grid, grid.mask_lidar, lo);
  }
  if (options.camera_mask) {
    CameraOptions co;
    co.angular_step_deg = options.camera_step_deg;
    co.ground_z += lift;
    auto rig = default_camera_rig();
    for (CameraSpec& c : rig) c.position.z() += lift;
    camera_mask(grid, grid.mask_camera, co, rig);
  }
  return grid;
}

}  // namespace occ::gen
