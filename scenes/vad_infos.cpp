// The VAD / OccWorld info dialect -> our ego frame (vad_infos.h).
#include "scenes/vad_infos.h"

#include <algorithm>
#include <cmath>

namespace occ::info_json {
namespace {

// nuScenes LIDAR_TOP calibration (identical across the dataset up to millimetres): used only when
// a VAD-style frame omits lidar2ego_*. Rotation (w, x, y, z) is -90 deg about z: LiDAR x (right)
// is ego -y, LiDAR y (forward) is ego +x.
const Eigen::Vector3d kNominalLidarToEgoTranslation(0.943713, 0.0, 1.84023);
const Eigen::Quaterniond kNominalLidarToEgoRotation(std::sqrt(0.5), 0.0, 0.0, -std::sqrt(0.5));

std::optional<AgentStatus> status_from_nuscenes_attribute(const std::string& a) {
  if (a.empty() || a == "None" || a == "none") return AgentStatus::None;
  if (a == "vehicle.moving" || a == "pedestrian.moving") return AgentStatus::Moving;
  if (a == "vehicle.stopped") return AgentStatus::Stopped;
  if (a == "vehicle.parked") return AgentStatus::Parked;
  if (a == "pedestrian.standing") return AgentStatus::Standing;
  if (a == "pedestrian.sitting_lying_down" || a == "sitting_lying_down")
    return AgentStatus::NotStanding;
  if (a == "cycle.with_rider") return AgentStatus::WithRider;
  if (a == "cycle.without_rider") return AgentStatus::WithoutRider;
  return parse_status(a);  // the short names some converters keep ("parked", "with_rider")
}

// Boxes of nuScenes categories outside the ten detection classes keep their raw taxonomy name
// ("movable_object.debris", "animal") or "ignore" in mmdet3d infos; they are not agents.
bool is_non_detection_name(const std::string& n) {
  return n == "ignore" || n == "animal" || n.find('.') != std::string::npos;
}

}  // namespace

Frame read_vad_frame(Value f, BoxFormat box_format, VadSceneState& state, const Context& ctx,
                     VadGaps& gaps) {
  Frame frame;
  frame.token = string_field(f, "token", ctx);

  // Timestamps: microseconds since the epoch in nuScenes; ours are seconds from scene start.
  if (has(f, "timestamp_us") || has(f, "timestamp")) {
    const char* key = has(f, "timestamp_us") ? "timestamp_us" : "timestamp";
    double us = finite_number(*find(f, key), ctx, key);
    if (!state.first_timestamp_us) state.first_timestamp_us = us;
    frame.timestamp = (us - *state.first_timestamp_us) * 1e-6;
  } else {
    ctx.fail("missing field 'timestamp_us'");
  }

  frame.ego_to_global = pose_from(
      numbers(require(f, "ego2global_translation", ctx), 3, ctx, "ego2global_translation"),
      numbers(require(f, "ego2global_rotation", ctx), 4, ctx, "ego2global_rotation"), ctx);
  Eigen::Isometry3d lidar_to_ego = Eigen::Isometry3d::Identity();
  if (has(f, "lidar2ego_translation") || has(f, "lidar2ego_rotation")) {
    lidar_to_ego = pose_from(
        numbers(require(f, "lidar2ego_translation", ctx), 3, ctx, "lidar2ego_translation"),
        numbers(require(f, "lidar2ego_rotation", ctx), 4, ctx, "lidar2ego_rotation"), ctx);
  } else {
    lidar_to_ego.linear() = kNominalLidarToEgoRotation.toRotationMatrix();
    lidar_to_ego.translation() = kNominalLidarToEgoTranslation;
  }
  // Planar part of the LiDAR -> ego rotation, for offsets, velocities and yaws.
  const Eigen::Matrix3d& R = lidar_to_ego.linear();
  const double lidar_yaw = std::atan2(R(1, 0), R(0, 0));
  const Eigen::Matrix2d R2 = Eigen::Rotation2Dd(lidar_yaw).toRotationMatrix();

  // Ego future: per-step LiDAR-frame offsets -> cumulative ego-frame waypoints.
  if (auto trajs = find(f, "gt_ego_fut_trajs")) {
    const Matrix offsets = matrix(*trajs, size_t(kFutureSteps), 2, ctx, "gt_ego_fut_trajs");
    std::vector<Eigen::Vector2d> off;
    for (size_t r = 0; r < offsets.rows; ++r)
      off.push_back(R2 * Eigen::Vector2d(offsets[r][0], offsets[r][1]));
    frame.ego_future = Trajectory::from_offsets(off, CoordFrame::Ego);
    if (auto masks = find(f, "gt_ego_fut_masks"))
      frame.ego_future.valid = flags(*masks, size_t(kFutureSteps), ctx, "gt_ego_fut_masks");
  }

  // Command: VAD one-hot (right, left, straight), the same order as DrivingCommand.
  if (auto cmd_json = find(f, "gt_ego_fut_cmd")) {
    auto cmd = numbers(*cmd_json, 3, ctx, "gt_ego_fut_cmd");
    int best = 0;
    for (int i = 1; i < 3; ++i)
      if (cmd[size_t(i)] > cmd[size_t(best)]) best = i;
    if (cmd[size_t(best)] <= 0) ctx.fail("gt_ego_fut_cmd is not a one-hot vector");
    frame.command = DrivingCommand(best);
  } else if (!frame.ego_future.points.empty()) {
    frame.command = command_from_final_offset(frame.ego_future.points.back());
  }

  // Ego speed: explicit, else the CAN bus velocity (pose message: pos 3, orientation 4, accel 3,
  // rotation rate 3, velocity 3). OccWorld's infos carry an all-zero can_bus where the CAN data is
  // missing: that is no reading, and like a missing one leaves the speed to the poses
  // (info_derive.h), which the scene's other frames give.
  frame.ego_speed_source = EgoSpeedSource::Unknown;
  auto can_bus = find(f, "can_bus");
  if (auto speed = find(f, "ego_speed")) {
    frame.ego_speed = finite_number(*speed, ctx, "ego_speed");
    frame.ego_speed_source = EgoSpeedSource::Recorded;
  } else if (can_bus && can_bus->is_array() && array_of(*can_bus).size() >= 16) {
    auto can = numbers(*can_bus, 0, ctx, "can_bus");
    if (std::any_of(can.begin(), can.end(), [](double c) { return c != 0; })) {
      frame.ego_speed = Eigen::Vector3d(can[13], can[14], can[15]).norm();
      frame.ego_speed_source = EgoSpeedSource::CanBus;
    }
  }
  gaps.speed = frame.ego_speed_source == EgoSpeedSource::Unknown;

  // Agents.
  auto attrs_json = find(f, "gt_attrs");
  gaps.statuses = !attrs_json;
  if (auto boxes_field = find(f, "gt_boxes")) {
    const Value boxes_json = *boxes_field;
    Value first_row;
    size_t cols = 7;
    if (boxes_json.is_array() && !array_of(boxes_json).at(0).get(first_row) && first_row.is_array())
      cols = array_of(first_row).size();
    if (cols < 7) ctx.fail("gt_boxes rows have " + std::to_string(cols) + " values, expected >= 7");
    // Columns 7, 8 (velocity, when present) may be null: nuScenes has boxes without a velocity.
    const Matrix boxes = matrix(boxes_json, 0, cols, ctx, "gt_boxes", 7);
    const size_t n = boxes.size();
    const Value names_json = require(f, "gt_names", ctx);
    const std::vector<Value> names =
        names_json.is_array() ? elements(names_json) : std::vector<Value>{};
    if (!names_json.is_array() || names.size() != n)
      ctx.fail("gt_names has " + std::to_string(names.size()) + " entries for " +
               std::to_string(n) + " gt_boxes");
    Matrix velocity, fut_mask;
    std::vector<double> fut;  // n x 12: (dx, dy) per future step
    if (auto v = find(f, "gt_velocity")) velocity = matrix(*v, n, 2, ctx, "gt_velocity", 0);
    if (auto ft_json = find(f, "gt_agent_fut_trajs")) {
      // (N, 12) flat or (N, 6, 2) nested.
      if (!ft_json->is_array()) ctx.fail("gt_agent_fut_trajs must be a list");
      const std::vector<Value> ft = elements(*ft_json);
      if (ft.size() != n)
        ctx.fail("gt_agent_fut_trajs has " + std::to_string(ft.size()) + " rows for " +
                 std::to_string(n) + " gt_boxes");
      fut.reserve(n * 2 * size_t(kFutureSteps));
      for (size_t i = 0; i < n; ++i) {
        const Matrix m = matrix(ft[i], size_t(kFutureSteps), 2, ctx, "gt_agent_fut_trajs");
        fut.insert(fut.end(), m.values.begin(), m.values.end());
      }
    }
    if (auto m = find(f, "gt_agent_fut_masks"))
      fut_mask = matrix(*m, n, size_t(kFutureSteps), ctx, "gt_agent_fut_masks");
    std::vector<Value> attrs;
    if (attrs_json) {
      if (attrs_json->is_array()) attrs = elements(*attrs_json);
      if (!attrs_json->is_array() || attrs.size() != n)
        ctx.fail("gt_attrs must have one entry per gt_box");
    }
    std::optional<Value> tracks_json;
    for (const char* key : {"instance_inds", "gt_ins_tokens", "instance_tokens"})
      if ((tracks_json = find(f, key))) break;
    std::vector<Value> tracks;
    if (tracks_json) {
      if (tracks_json->is_array()) tracks = elements(*tracks_json);
      if (!tracks_json->is_array() || tracks.size() != n)
        ctx.fail("instance ids must have one entry per gt_box");
    }

    for (size_t i = 0; i < n; ++i) {
      const Context actx = ctx.item(".gt_boxes", i);
      if (!names[i].is_string()) actx.fail("gt_names entry is not a string");
      std::string name = as_string(names[i]);
      auto cat = parse_category(name);
      if (!cat) {
        if (is_non_detection_name(name)) continue;
        actx.fail("unknown category '" + name + "'");
      }
      const double* b = boxes[i];
      AgentBox box;
      box.category = *cat;
      Eigen::Vector3d c_lidar(b[0], b[1], b[2]);
      box.center_ego = lidar_to_ego * c_lidar;
      double yaw_lidar;
      if (box_format == BoxFormat::WlhSecond) {
        box.size = Eigen::Vector3d(b[4], b[3], b[5]);
        yaw_lidar = -b[6] - M_PI / 2;
      } else {
        box.size = Eigen::Vector3d(b[3], b[4], b[5]);
        yaw_lidar = b[6];
      }
      if (box.size.minCoeff() <= 0) actx.fail("box size must be positive");
      box.yaw_ego = wrap_angle(yaw_lidar + lidar_yaw);
      Eigen::Vector2d v_lidar = Eigen::Vector2d::Zero();
      if (!velocity.empty())
        v_lidar = Eigen::Vector2d(velocity[i][0], velocity[i][1]);
      else if (cols >= 9)
        v_lidar = Eigen::Vector2d(b[7], b[8]);
      // NaN (null in the JSON) is how nuScenes marks a box whose velocity it could not estimate
      // (mmdet3d treats it as unknown): kept as unknown rather than refusing the dataset.
      if (v_lidar.allFinite()) {
        box.velocity_ego = R2 * v_lidar;
      } else {
        box.velocity_known = false;
      }
      if (!fut.empty()) {
        std::vector<Eigen::Vector2d> off;
        for (int t = 0; t < kFutureSteps; ++t)
          off.push_back(R2 * Eigen::Vector2d(fut[(i * size_t(kFutureSteps) + size_t(t)) * 2],
                                             fut[(i * size_t(kFutureSteps) + size_t(t)) * 2 + 1]));
        box.future = Trajectory::from_offsets(off, CoordFrame::Ego);
        for (auto& p : box.future.points) p += box.center_ego.head<2>();
        if (!fut_mask.empty())
          for (int t = 0; t < kFutureSteps; ++t)
            box.future.valid[size_t(t)] = fut_mask[i][size_t(t)] != 0;
      }
      if (!attrs.empty()) {
        std::string a = attrs[i].is_string() ? as_string(attrs[i]) : "";
        auto st = status_from_nuscenes_attribute(a);
        if (!st) actx.fail("unknown attribute '" + a + "'");
        box.status = *st;
      }
      if (!tracks.empty()) {
        const Value t = tracks[i];
        int64_t id;
        if (!t.get_int64().get(id)) {
          box.track_id = int(id);
        } else if (t.is_string()) {
          auto [it, inserted] = state.track_ids.emplace(as_string(t), int(state.track_ids.size()));
          box.track_id = it->second;
        } else {
          actx.fail("instance id must be an integer or a token string");
        }
      }
      frame.agents.push_back(std::move(box));
    }
  }
  return frame;
}

}  // namespace occ::info_json
