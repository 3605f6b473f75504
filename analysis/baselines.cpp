#include "analysis/baselines.h"

#include <algorithm>
#include <cmath>

#include "scenes/classes.h"
#include "scenes/error.h"

namespace occ {
namespace {

double step_dt(const Scene& scene, int a, int b) {
  const double dt = scene.frames[size_t(b)].timestamp - scene.frames[size_t(a)].timestamp;
  return dt > 1e-3 ? dt : kStepSeconds * (b - a);
}

// Marks, per source voxel, the index of the agent box that owns it (object classes only), or -1.
std::vector<int32_t> assign_agent_voxels(const OccupancyGrid& g,
                                         const std::vector<AgentBox>& agents, double margin) {
  const GridSpec& s = g.spec;
  std::vector<int32_t> owner(s.count(), -1);
  for (size_t a = 0; a < agents.size(); ++a) {
    const AgentBox& box = agents[a];
    const double c = std::cos(box.yaw_ego), sn = std::sin(box.yaw_ego);
    const double hl = 0.5 * box.size.x() + margin, hw = 0.5 * box.size.y() + margin;
    const double hh = 0.5 * box.size.z() + margin;
    const double ex = std::abs(c) * hl + std::abs(sn) * hw,
                 ey = std::abs(sn) * hl + std::abs(c) * hw;
    auto lo = [&](double v, float o) { return int(std::floor((v - o) / s.voxel_size)); };
    const int i0 = std::max(0, lo(box.center_ego.x() - ex, s.origin.x()));
    const int i1 = std::min(s.nx - 1, lo(box.center_ego.x() + ex, s.origin.x()));
    const int j0 = std::max(0, lo(box.center_ego.y() - ey, s.origin.y()));
    const int j1 = std::min(s.ny - 1, lo(box.center_ego.y() + ey, s.origin.y()));
    const int k0 = std::max(0, lo(box.center_ego.z() - hh, s.origin.z()));
    const int k1 = std::min(s.nz - 1, lo(box.center_ego.z() + hh, s.origin.z()));
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) {
        const Eigen::Vector3f p = s.voxel_center(i, j, 0);
        const double dx = p.x() - box.center_ego.x(), dy = p.y() - box.center_ego.y();
        if (std::abs(dx * c + dy * sn) > hl || std::abs(-dx * sn + dy * c) > hw) continue;
        for (int k = k0; k <= k1; ++k) {
          const size_t idx = s.index(i, j, k);
          if (is_object_class(g.semantics[idx])) owner[idx] = int32_t(a);
        }
      }
  }
  return owner;
}

}  // namespace

std::optional<BaselineMethod> parse_baseline_method(std::string_view n) {
  if (n == "copy") return BaselineMethod::Copy;
  if (n == "warp") return BaselineMethod::Warp;
  return std::nullopt;
}

std::optional<EgoMotionSource> parse_ego_motion(std::string_view n) {
  if (n == "gt") return EgoMotionSource::GroundTruth;
  if (n == "cv") return EgoMotionSource::ConstantVelocity;
  return std::nullopt;
}

std::optional<AgentMotion> parse_agent_motion(std::string_view n) {
  if (n == "static") return AgentMotion::Static;
  if (n == "cv") return AgentMotion::ConstantVelocity;
  return std::nullopt;
}

std::string describe(const BaselineOptions& o) {
  if (o.method == BaselineMethod::Copy) return "copy (last observed frame repeated)";
  return std::string("warp (ego motion: ") +
         (o.ego_motion == EgoMotionSource::GroundTruth ? "ground-truth poses (oracle)"
                                                       : "constant velocity") +
         ", agents: " +
         (o.agents == AgentMotion::Static ? "fixed in the world" : "constant velocity") + ")";
}

Eigen::Vector2d ego_velocity(const Scene& scene, int frame) {
  if (frame < 0 || frame >= int(scene.frames.size()))
    throw Error(scene.name, "frame index " + std::to_string(frame) + " out of range");
  const Frame& cur = scene.frames[size_t(frame)];
  if (frame == 0) return {cur.ego_speed, 0.0};
  const Frame& prev = scene.frames[size_t(frame - 1)];
  const Eigen::Vector3d prev_in_cur =
      (cur.ego_to_global.inverse() * prev.ego_to_global).translation();
  return -prev_in_cur.head<2>() / step_dt(scene, frame - 1, frame);
}

Trajectory constant_velocity_plan(const Scene& scene, int frame, int horizon) {
  const Eigen::Vector2d v = ego_velocity(scene, frame);
  Trajectory t;
  t.frame = CoordFrame::Ego;
  for (int s = 0; s < horizon; ++s) {
    t.points.push_back(v * (s + 1) * kStepSeconds);
    t.valid.push_back(true);
  }
  return t;
}

std::vector<Eigen::Isometry3d> future_ego_poses(const Scene& scene, int frame, int horizon,
                                                EgoMotionSource source) {
  std::vector<Eigen::Isometry3d> out;
  if (source == EgoMotionSource::GroundTruth) {
    const Eigen::Isometry3d global_to_cur = scene.frames.at(size_t(frame)).ego_to_global.inverse();
    for (int t = 0; t < horizon; ++t) {
      const int f = frame + t + 1;
      if (f >= int(scene.frames.size()))
        throw Error(scene.name, "ground-truth ego motion needs frame " + std::to_string(f) +
                                    " but the scene has " + std::to_string(scene.frames.size()));
      out.push_back(global_to_cur * scene.frames[size_t(f)].ego_to_global);
    }
    return out;
  }
  const Eigen::Vector2d v = ego_velocity(scene, frame);
  for (int t = 0; t < horizon; ++t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() << v * (t + 1) * kStepSeconds, 0.0;
    out.push_back(T);
  }
  return out;
}

OccupancyGrid warp_grid(const OccupancyGrid& current, const Eigen::Isometry3d& current_from_future,
                        const std::vector<AgentBox>& agents, double dt, AgentMotion agents_motion,
                        double box_margin) {
  const GridSpec& s = current.spec;
  OccupancyGrid out = OccupancyGrid::empty(s);
  std::vector<int32_t> owner;
  if (agents_motion == AgentMotion::ConstantVelocity)
    owner = assign_agent_voxels(current, agents, box_margin);

  // Step 1: the static world, by backward mapping (every future voxel looks up its source, so
  // rotations leave no holes). Voxels owned by a moving agent are vacated.
  const Eigen::Matrix3f R = current_from_future.rotation().cast<float>();
  const Eigen::Vector3f tr = current_from_future.translation().cast<float>();
  const float inv = 1.0f / s.voxel_size;
  for (int i = 0; i < s.nx; ++i) {
    for (int j = 0; j < s.ny; ++j) {
      const Eigen::Vector3f col = R * s.voxel_center(i, j, 0) + tr;
      const Eigen::Vector3f dk = R.col(2) * s.voxel_size;
      for (int k = 0; k < s.nz; ++k) {
        const Eigen::Vector3f p = (col + float(k) * dk - s.origin) * inv;
        const int si = int(std::floor(p.x())), sj = int(std::floor(p.y())),
                  sk = int(std::floor(p.z()));
        if (!s.contains(si, sj, sk)) continue;
        const size_t src = s.index(si, sj, sk);
        if (!owner.empty() && owner[src] >= 0) continue;
        out.semantics[s.index(i, j, k)] = current.semantics[src];
      }
    }
  }
  if (owner.empty()) return out;

  // Step 2: agents' voxels, forward-mapped after moving them by velocity * dt in the current frame.
  const Eigen::Isometry3d future_from_current = current_from_future.inverse();
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) {
        const size_t src = s.index(i, j, k);
        if (owner[src] < 0) continue;
        const AgentBox& a = agents[size_t(owner[src])];
        Eigen::Vector3d p = s.voxel_center(i, j, k).cast<double>();
        p.head<2>() += a.velocity_ego * dt;
        const auto dst = s.locate((future_from_current * p).cast<float>());
        if (dst) out.semantics[s.index(dst->x(), dst->y(), dst->z())] = current.semantics[src];
      }
  return out;
}

Forecast baseline_forecast(const Scene& scene, int frame, const OccupancyGrid& last_observed,
                           const BaselineOptions& o) {
  Forecast f;
  f.scene = scene.name;
  f.token = scene.frames.at(size_t(frame)).token;
  f.ego_trajectory = constant_velocity_plan(scene, frame, o.horizon);
  if (o.method == BaselineMethod::Copy) {
    OccupancyGrid g = last_observed;
    g.mask_lidar.clear();
    g.mask_camera.clear();
    f.steps.assign(size_t(o.horizon), g);
    return f;
  }
  const auto poses = future_ego_poses(scene, frame, o.horizon, o.ego_motion);
  const auto& agents = scene.frames[size_t(frame)].agents;
  for (int t = 0; t < o.horizon; ++t)
    f.steps.push_back(warp_grid(last_observed, poses[size_t(t)], agents, (t + 1) * kStepSeconds,
                                o.agents, o.box_margin));
  return f;
}

}  // namespace occ
