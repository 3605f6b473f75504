// The dataset info file occ_infos.json (schema in docs/DATA.md). Frames come in one of two
// dialects: ours (ego frame, cumulative trajectories) and the VAD/OccWorld info fields (LiDAR
// frame, per-step offsets), which are converted to the ego frame here so that real nuScenes
// infos read like generated ones.
#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormatName = "occ-infos";
constexpr int kFormatVersion = 1;

// nuScenes LIDAR_TOP calibration (identical across the dataset up to millimetres): used only when
// a VAD-style frame omits lidar2ego_*. Rotation (w, x, y, z) is -90 deg about z: LiDAR x (right)
// is ego -y, LiDAR y (forward) is ego +x.
const Eigen::Vector3d kNominalLidarToEgoTranslation(0.943713, 0.0, 1.84023);
const Eigen::Quaterniond kNominalLidarToEgoRotation(std::sqrt(0.5), 0.0, 0.0, -std::sqrt(0.5));

// How VAD-style gt_boxes encode size and yaw.
enum class BoxFormat {
  WlhSecond,  // mmdet3d < 1.0 (VAD, OccWorld): (x, y, z, w, l, h, -yaw - pi/2)
  Lwh,        // mmdet3d >= 1.0: (x, y, z, l, w, h, yaw)
};

double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  return a - M_PI;
}

// Rounds stored lengths to 0.1 mm and angles to 1e-5 rad: the info file stays compact and
// nothing physical is lost. Dividing by the integer scale gives the shortest decimal (0.7, not
// 0.7000000000000001). Quaternions keep 12 decimals, so that reading and rewriting a file
// reproduces it byte for byte.
double round_to(double v, double scale) { return std::round(v * scale) / scale; }
double round_m(double v) { return round_to(v, 1e4); }

// Where in the info file a value sits, for error messages.
struct Context {
  const std::string* file;
  std::string path;
  [[noreturn]] void fail(const std::string& what) const { throw Error(*file, path + ": " + what); }
  Context at(const std::string& more) const { return Context{file, path + more}; }
};

const json& require(const json& obj, const char* key, const Context& ctx) {
  auto it = obj.find(key);
  if (it == obj.end()) ctx.fail(std::string("missing field '") + key + "'");
  return *it;
}

double number(const json& v, const Context& ctx) {
  if (!v.is_number()) ctx.fail("expected a number, found " + std::string(v.type_name()));
  double d = v.get<double>();
  if (!std::isfinite(d)) ctx.fail("value is not finite");
  return d;
}

// `null` in JSON is how Python's json writes NaN when asked not to emit invalid JSON; NaN in
// numeric fields is rejected with a clear message either way.
double finite_number(const json& v, const Context& ctx, const char* what) {
  if (v.is_null()) ctx.fail(std::string(what) + " is NaN or null");
  if (v.is_number_float() && !std::isfinite(v.get<double>()))
    ctx.fail(std::string(what) + " is NaN or infinite");
  return number(v, ctx);
}

std::vector<double> numbers(const json& v, size_t n, const Context& ctx, const char* what) {
  if (!v.is_array()) ctx.fail(std::string(what) + " must be a list of numbers");
  if (n != 0 && v.size() != n)
    ctx.fail(std::string(what) + " has " + std::to_string(v.size()) + " values, expected " +
             std::to_string(n));
  std::vector<double> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i)
    out.push_back(finite_number(v[i], ctx, what));
  return out;
}

// A (rows, cols) matrix given as nested lists [[...], ...] or flat [...]; rows = 0 means any.
std::vector<std::vector<double>> matrix(const json& v, size_t rows, size_t cols, const Context& ctx,
                                        const char* what) {
  if (!v.is_array()) ctx.fail(std::string(what) + " must be a list");
  std::vector<std::vector<double>> out;
  if (!v.empty() && !v[0].is_array()) {
    std::vector<double> flat = numbers(v, 0, ctx, what);
    if (flat.size() % cols)
      ctx.fail(std::string(what) + " has " + std::to_string(flat.size()) +
               " values, not a multiple of " + std::to_string(cols));
    for (size_t r = 0; r < flat.size() / cols; ++r)
      out.emplace_back(flat.begin() + long(r * cols), flat.begin() + long((r + 1) * cols));
  } else {
    for (const auto& row : v) out.push_back(numbers(row, cols, ctx, what));
  }
  if (rows != 0 && out.size() != rows)
    ctx.fail(std::string(what) + " has " + std::to_string(out.size()) + " rows, expected " +
             std::to_string(rows));
  return out;
}

std::vector<bool> flags(const json& v, size_t n, const Context& ctx, const char* what) {
  if (!v.is_array()) ctx.fail(std::string(what) + " must be a list");
  if (v.size() != n)
    ctx.fail(std::string(what) + " has " + std::to_string(v.size()) + " entries, expected " +
             std::to_string(n));
  std::vector<bool> out;
  for (const auto& f : v) {
    if (f.is_boolean()) out.push_back(f.get<bool>());
    else if (f.is_number()) out.push_back(f.get<double>() != 0);
    else ctx.fail(std::string(what) + " entries must be booleans or 0/1");
  }
  return out;
}

Eigen::Isometry3d pose_from(const std::vector<double>& t, const std::vector<double>& q_wxyz,
                            const Context& ctx) {
  Eigen::Quaterniond q(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3]);
  double norm = q.norm();
  if (!(norm > 0.5 && norm < 1.5))
    ctx.fail("rotation quaternion has norm " + std::to_string(norm) + ", expected 1");
  q.normalize();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return pose;
}

void check_name(const std::string& name, const Context& ctx, const char* what) {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
      name.find('\\') != std::string::npos)
    ctx.fail(std::string(what) + " '" + name + "' cannot be used as a folder name");
}

std::string string_field(const json& obj, const char* key, const Context& ctx) {
  const json& v = require(obj, key, ctx);
  if (!v.is_string()) ctx.fail(std::string("'") + key + "' must be a string");
  return v.get<std::string>();
}

// ---- Our dialect ------------------------------------------------------------------------------

Trajectory read_trajectory(const json& v, const Context& ctx) {
  Trajectory tr;
  tr.frame = CoordFrame::Ego;
  if (v.contains("frame") && v["frame"] != "ego")
    ctx.fail("trajectories in the info file must be in the ego frame");
  auto pts = matrix(require(v, "points", ctx), 0, 2, ctx, "points");
  if (!pts.empty() && pts.size() != size_t(kFutureSteps))
    ctx.fail("trajectory has " + std::to_string(pts.size()) + " points, expected " +
             std::to_string(kFutureSteps) + " (or none)");
  for (const auto& p : pts) tr.points.emplace_back(p[0], p[1]);
  tr.valid = v.contains("valid") ? flags(v["valid"], pts.size(), ctx, "valid")
                                 : std::vector<bool>(pts.size(), true);
  return tr;
}

json write_trajectory(const Trajectory& tr, const std::string& where) {
  if (tr.frame != CoordFrame::Ego)
    throw Error(where, "trajectory is in the " + std::string(coord_frame_name(tr.frame)) +
                           " frame; the info file stores ego-frame trajectories");
  if (!tr.points.empty() && tr.points.size() != size_t(kFutureSteps))
    throw Error(where, "trajectory has " + std::to_string(tr.points.size()) + " points, expected " +
                           std::to_string(kFutureSteps));
  if (tr.valid.size() != tr.points.size())
    throw Error(where, "trajectory has " + std::to_string(tr.points.size()) + " points but " +
                           std::to_string(tr.valid.size()) + " validity flags");
  json pts = json::array(), valid = json::array();
  for (size_t t = 0; t < tr.points.size(); ++t) {
    if (!tr.points[t].allFinite()) throw Error(where, "trajectory point is NaN");
    pts.push_back({round_m(tr.points[t].x()), round_m(tr.points[t].y())});
    valid.push_back(bool(tr.valid[t]));
  }
  // "valid" is left out when every waypoint is valid (the common case; readers default to it).
  bool all_valid = std::all_of(tr.valid.begin(), tr.valid.end(), [](bool v) { return v; });
  if (all_valid) return json{{"points", pts}};
  return json{{"points", pts}, {"valid", valid}};
}

AgentBox read_agent(const json& a, const Context& ctx) {
  AgentBox box;
  if (!a.is_object()) ctx.fail("agent must be an object");
  box.track_id = a.contains("track_id") ? int(number(a["track_id"], ctx.at(".track_id"))) : -1;
  std::string category = string_field(a, "category", ctx);
  auto cat = parse_category(category);
  if (!cat) ctx.fail("unknown category '" + category + "'");
  box.category = *cat;
  std::string status = a.contains("status") ? a["status"].get<std::string>() : "";
  auto st = parse_status(status);
  if (!st) ctx.fail("unknown status '" + status + "'");
  box.status = *st;
  auto c = numbers(require(a, "center", ctx), 3, ctx, "center");
  auto s = numbers(require(a, "size", ctx), 3, ctx, "size");
  if (s[0] <= 0 || s[1] <= 0 || s[2] <= 0) ctx.fail("size must be positive");
  box.center_ego = Eigen::Vector3d(c[0], c[1], c[2]);
  box.size = Eigen::Vector3d(s[0], s[1], s[2]);
  box.yaw_ego = finite_number(require(a, "yaw", ctx), ctx, "yaw");
  auto v = a.contains("velocity") ? numbers(a["velocity"], 2, ctx, "velocity")
                                  : std::vector<double>{0, 0};
  box.velocity_ego = Eigen::Vector2d(v[0], v[1]);
  if (a.contains("future")) box.future = read_trajectory(a["future"], ctx.at(".future"));
  return box;
}

json write_agent(const AgentBox& b, const std::string& where) {
  if (!b.center_ego.allFinite() || !b.size.allFinite() || !std::isfinite(b.yaw_ego) ||
      !b.velocity_ego.allFinite())
    throw Error(where, "agent " + std::to_string(b.track_id) + " has a NaN value");
  json a = {{"track_id", b.track_id},
            {"category", std::string(category_name(b.category))},
            {"status", std::string(status_name(b.status))},
            {"center", {round_m(b.center_ego.x()), round_m(b.center_ego.y()), round_m(b.center_ego.z())}},
            {"size", {round_m(b.size.x()), round_m(b.size.y()), round_m(b.size.z())}},
            {"yaw", round_to(wrap_angle(b.yaw_ego), 1e5)},
            {"velocity", {round_m(b.velocity_ego.x()), round_m(b.velocity_ego.y())}}};
  if (!b.future.points.empty()) a["future"] = write_trajectory(b.future, where);
  return a;
}

std::optional<DrivingCommand> parse_command(const std::string& s) {
  for (auto c : {DrivingCommand::TurnRight, DrivingCommand::TurnLeft, DrivingCommand::GoStraight})
    if (command_name(c) == s) return c;
  return std::nullopt;
}

Frame read_native_frame(const json& f, const Context& ctx) {
  Frame frame;
  frame.token = string_field(f, "token", ctx);
  frame.timestamp = finite_number(require(f, "timestamp", ctx), ctx, "timestamp");
  const json& pose = require(f, "ego_to_global", ctx);
  Context pctx = ctx.at(".ego_to_global");
  frame.ego_to_global =
      pose_from(numbers(require(pose, "translation", pctx), 3, pctx, "ego_to_global translation"),
                numbers(require(pose, "rotation", pctx), 4, pctx, "ego_to_global rotation"), pctx);
  frame.ego_speed = f.contains("ego_speed") ? finite_number(f["ego_speed"], ctx, "ego_speed") : 0;
  if (f.contains("command")) {
    std::string c = f["command"].is_string() ? f["command"].get<std::string>() : "";
    auto cmd = parse_command(c);
    if (!cmd) ctx.fail("unknown command '" + f["command"].dump() +
                       "' (expected \"turn right\", \"turn left\" or \"go straight\")");
    frame.command = *cmd;
  }
  if (f.contains("ego_future")) frame.ego_future = read_trajectory(f["ego_future"], ctx.at(".ego_future"));
  if (f.contains("agents")) {
    const json& agents = f["agents"];
    if (!agents.is_array()) ctx.fail("'agents' must be a list");
    for (size_t i = 0; i < agents.size(); ++i)
      frame.agents.push_back(read_agent(agents[i], ctx.at(".agents[" + std::to_string(i) + "]")));
  }
  return frame;
}

// ---- The VAD / OccWorld dialect ---------------------------------------------------------------

std::optional<AgentStatus> status_from_nuscenes_attribute(const std::string& a) {
  if (a.empty() || a == "None" || a == "none") return AgentStatus::None;
  if (a == "vehicle.moving" || a == "pedestrian.moving") return AgentStatus::Moving;
  if (a == "vehicle.stopped") return AgentStatus::Stopped;
  if (a == "vehicle.parked") return AgentStatus::Parked;
  if (a == "pedestrian.standing") return AgentStatus::Standing;
  if (a == "pedestrian.sitting_lying_down") return AgentStatus::NotStanding;
  if (a == "cycle.with_rider") return AgentStatus::WithRider;
  if (a == "cycle.without_rider") return AgentStatus::WithoutRider;
  return parse_status(a);
}

// Boxes of nuScenes categories outside the ten detection classes keep their raw taxonomy name
// ("movable_object.debris", "animal") or "ignore" in mmdet3d infos; they are not agents.
bool is_non_detection_name(const std::string& n) {
  return n == "ignore" || n == "animal" || n.find('.') != std::string::npos;
}

// Per-scene state of the VAD reader: instance tokens become small stable track ids.
struct VadSceneState {
  std::unordered_map<std::string, int> track_ids;
  std::optional<double> first_timestamp_us;
};

Frame read_vad_frame(const json& f, BoxFormat box_format, VadSceneState& state, const Context& ctx) {
  Frame frame;
  frame.token = string_field(f, "token", ctx);

  // Timestamps: microseconds since the epoch in nuScenes; ours are seconds from scene start.
  if (f.contains("timestamp_us") || f.contains("timestamp")) {
    const char* key = f.contains("timestamp_us") ? "timestamp_us" : "timestamp";
    double us = finite_number(f[key], ctx, key);
    if (!state.first_timestamp_us) state.first_timestamp_us = us;
    frame.timestamp = (us - *state.first_timestamp_us) * 1e-6;
  } else {
    ctx.fail("missing field 'timestamp_us'");
  }

  frame.ego_to_global = pose_from(
      numbers(require(f, "ego2global_translation", ctx), 3, ctx, "ego2global_translation"),
      numbers(require(f, "ego2global_rotation", ctx), 4, ctx, "ego2global_rotation"), ctx);
  Eigen::Isometry3d lidar_to_ego = Eigen::Isometry3d::Identity();
  if (f.contains("lidar2ego_translation") || f.contains("lidar2ego_rotation")) {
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
  if (f.contains("gt_ego_fut_trajs")) {
    auto offsets = matrix(f["gt_ego_fut_trajs"], size_t(kFutureSteps), 2, ctx, "gt_ego_fut_trajs");
    std::vector<Eigen::Vector2d> off;
    for (const auto& o : offsets) off.push_back(R2 * Eigen::Vector2d(o[0], o[1]));
    frame.ego_future = Trajectory::from_offsets(off, CoordFrame::Ego);
    if (f.contains("gt_ego_fut_masks"))
      frame.ego_future.valid = flags(f["gt_ego_fut_masks"], size_t(kFutureSteps), ctx, "gt_ego_fut_masks");
  }

  // Command: VAD one-hot (right, left, straight), the same order as DrivingCommand.
  if (f.contains("gt_ego_fut_cmd")) {
    auto cmd = numbers(f["gt_ego_fut_cmd"], 3, ctx, "gt_ego_fut_cmd");
    int best = 0;
    for (int i = 1; i < 3; ++i)
      if (cmd[size_t(i)] > cmd[size_t(best)]) best = i;
    if (cmd[size_t(best)] <= 0) ctx.fail("gt_ego_fut_cmd is not a one-hot vector");
    frame.command = DrivingCommand(best);
  } else if (!frame.ego_future.points.empty()) {
    frame.command = command_from_final_offset(frame.ego_future.points.back());
  }

  // Ego speed: explicit, else the CAN bus velocity (pose message: pos 3, orientation 4, accel 3,
  // rotation rate 3, velocity 3), else the first future step.
  if (f.contains("ego_speed")) {
    frame.ego_speed = finite_number(f["ego_speed"], ctx, "ego_speed");
  } else if (f.contains("can_bus") && f["can_bus"].is_array() && f["can_bus"].size() >= 16) {
    auto can = numbers(f["can_bus"], 0, ctx, "can_bus");
    frame.ego_speed = Eigen::Vector3d(can[13], can[14], can[15]).norm();
  } else if (!frame.ego_future.points.empty() && frame.ego_future.valid[0]) {
    frame.ego_speed = frame.ego_future.points[0].norm() / kStepSeconds;
  }

  // Agents.
  if (f.contains("gt_boxes")) {
    const json& boxes_json = f["gt_boxes"];
    size_t cols = boxes_json.is_array() && !boxes_json.empty() && boxes_json[0].is_array()
                      ? boxes_json[0].size() : 7;
    if (cols < 7) ctx.fail("gt_boxes rows have " + std::to_string(cols) + " values, expected >= 7");
    auto boxes = matrix(boxes_json, 0, cols, ctx, "gt_boxes");
    const size_t n = boxes.size();
    const json& names = require(f, "gt_names", ctx);
    if (!names.is_array() || names.size() != n)
      ctx.fail("gt_names has " + std::to_string(names.is_array() ? names.size() : 0) +
               " entries for " + std::to_string(n) + " gt_boxes");
    std::vector<std::vector<double>> velocity, fut, fut_mask;
    if (f.contains("gt_velocity")) velocity = matrix(f["gt_velocity"], n, 2, ctx, "gt_velocity");
    if (f.contains("gt_agent_fut_trajs")) {
      // (N, 12) flat or (N, 6, 2) nested.
      const json& ft = f["gt_agent_fut_trajs"];
      if (ft.size() != n) ctx.fail("gt_agent_fut_trajs has " + std::to_string(ft.size()) +
                                   " rows for " + std::to_string(n) + " gt_boxes");
      for (size_t i = 0; i < n; ++i) {
        std::vector<double> flat;
        for (const auto& r : matrix(ft[i], size_t(kFutureSteps), 2, ctx, "gt_agent_fut_trajs"))
          flat.insert(flat.end(), r.begin(), r.end());
        fut.push_back(std::move(flat));
      }
    }
    if (f.contains("gt_agent_fut_masks"))
      fut_mask = matrix(f["gt_agent_fut_masks"], n, size_t(kFutureSteps), ctx, "gt_agent_fut_masks");
    const json* attrs = f.contains("gt_attrs") ? &f["gt_attrs"] : nullptr;
    if (attrs && (!attrs->is_array() || attrs->size() != n))
      ctx.fail("gt_attrs must have one entry per gt_box");
    const json* tracks = nullptr;
    for (const char* key : {"instance_inds", "gt_ins_tokens", "instance_tokens"})
      if (f.contains(key)) {
        tracks = &f[key];
        break;
      }
    if (tracks && (!tracks->is_array() || tracks->size() != n))
      ctx.fail("instance ids must have one entry per gt_box");

    for (size_t i = 0; i < n; ++i) {
      Context actx = ctx.at(".gt_boxes[" + std::to_string(i) + "]");
      if (!names[i].is_string()) actx.fail("gt_names entry is not a string");
      std::string name = names[i].get<std::string>();
      auto cat = parse_category(name);
      if (!cat) {
        if (is_non_detection_name(name)) continue;
        actx.fail("unknown category '" + name + "'");
      }
      const auto& b = boxes[i];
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
      if (!velocity.empty()) v_lidar = Eigen::Vector2d(velocity[i][0], velocity[i][1]);
      else if (cols >= 9) v_lidar = Eigen::Vector2d(b[7], b[8]);
      box.velocity_ego = R2 * v_lidar;
      if (!fut.empty()) {
        std::vector<Eigen::Vector2d> off;
        for (int t = 0; t < kFutureSteps; ++t)
          off.push_back(R2 * Eigen::Vector2d(fut[i][size_t(2 * t)], fut[i][size_t(2 * t + 1)]));
        box.future = Trajectory::from_offsets(off, CoordFrame::Ego);
        for (auto& p : box.future.points) p += box.center_ego.head<2>();
        if (!fut_mask.empty())
          for (int t = 0; t < kFutureSteps; ++t) box.future.valid[size_t(t)] = fut_mask[i][size_t(t)] != 0;
      }
      if (attrs) {
        std::string a = (*attrs)[i].is_string() ? (*attrs)[i].get<std::string>() : "";
        auto st = status_from_nuscenes_attribute(a);
        if (!st) actx.fail("unknown attribute '" + a + "'");
        box.status = *st;
      }
      if (tracks) {
        const json& t = (*tracks)[i];
        if (t.is_number_integer()) {
          box.track_id = t.get<int>();
        } else if (t.is_string()) {
          auto [it, inserted] =
              state.track_ids.emplace(t.get<std::string>(), int(state.track_ids.size()));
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

}  // namespace

Dataset read_dataset(const fs::path& root) {
  const fs::path info_path = root / kDatasetInfoFile;
  const std::string file = info_path.string();
  std::error_code ec;
  if (!fs::exists(info_path, ec)) {
    if (fs::is_directory(root / "gts", ec))
      throw Error(file, "not found, but " + (root / "gts").string() +
                            " is there: real Occ3D data needs its info pickles converted first "
                            "(scripts/convert_nuscenes_infos.py, see docs/DATA.md)");
    throw Error(file, "dataset info file not found (is " + root.string() + " a dataset folder?)");
  }
  json doc;
  try {
    doc = json::parse(read_file(info_path));
  } catch (const json::parse_error& e) {
    throw Error(file, std::string("invalid JSON: ") + e.what());
  }

  Dataset ds;
  ds.root = root.string();
  Context top{&file, "$"};
  try {
    if (!doc.is_object()) top.fail("the info file must hold a JSON object");
    if (doc.contains("format") && doc["format"] != kFormatName)
      top.fail("'format' is " + doc["format"].dump() + ", expected \"" + kFormatName + "\"");
    if (doc.contains("version") && (!doc["version"].is_number_integer() ||
                                    doc["version"].get<int>() > kFormatVersion))
      top.fail("'version' " + doc["version"].dump() + " is newer than this reader (" +
               std::to_string(kFormatVersion) + ")");
    BoxFormat box_format = BoxFormat::WlhSecond;
    if (doc.contains("box_format")) {
      if (doc["box_format"] == "wlh_second") box_format = BoxFormat::WlhSecond;
      else if (doc["box_format"] == "lwh") box_format = BoxFormat::Lwh;
      else top.fail("'box_format' must be \"wlh_second\" or \"lwh\"");
    }

    const json& scenes = require(doc, "scenes", top);
    if (!scenes.is_array()) top.fail("'scenes' must be a list");
    std::unordered_set<std::string> scene_names, tokens;
    for (size_t s = 0; s < scenes.size(); ++s) {
      Context sctx = top.at(".scenes[" + std::to_string(s) + "]");
      Scene scene;
      scene.name = string_field(scenes[s], "name", sctx);
      check_name(scene.name, sctx, "scene name");
      sctx = top.at(".scenes[" + std::to_string(s) + "] (" + scene.name + ")");
      if (!scene_names.insert(scene.name).second) sctx.fail("duplicate scene name");
      const json& frames = require(scenes[s], "frames", sctx);
      if (!frames.is_array()) sctx.fail("'frames' must be a list");
      VadSceneState vad;
      for (size_t i = 0; i < frames.size(); ++i) {
        const json& f = frames[i];
        Context fctx = sctx.at(".frames[" + std::to_string(i) + "]");
        if (!f.is_object()) fctx.fail("frame must be an object");
        if (f.contains("token") && f["token"].is_string())
          fctx = sctx.at(".frames[" + std::to_string(i) + "] (token " + f["token"].get<std::string>() + ")");
        Frame frame;
        if (f.contains("ego_to_global")) frame = read_native_frame(f, fctx);
        else if (f.contains("ego2global_translation")) frame = read_vad_frame(f, box_format, vad, fctx);
        else fctx.fail("frame has neither 'ego_to_global' nor the VAD field 'ego2global_translation'");
        check_name(frame.token, fctx, "token");
        if (!tokens.insert(frame.token).second) fctx.fail("duplicate sample token");
        if (!scene.frames.empty() && !(frame.timestamp > scene.frames.back().timestamp))
          fctx.fail("frames are not in time order (timestamp " + std::to_string(frame.timestamp) +
                    " s after " + std::to_string(scene.frames.back().timestamp) + " s)");
        scene.frames.push_back(std::move(frame));
      }
      ds.scenes.push_back(std::move(scene));
    }

    if (doc.contains("splits")) {
      const json& splits = doc["splits"];
      if (!splits.is_object()) top.fail("'splits' must map split names to lists of scene names");
      for (auto it = splits.begin(); it != splits.end(); ++it) {
        Context spctx = top.at(".splits." + it.key());
        if (!it.value().is_array()) spctx.fail("a split must be a list of scene names");
        std::vector<std::string> names;
        for (const auto& n : it.value()) {
          if (!n.is_string()) spctx.fail("scene names must be strings");
          if (!scene_names.count(n.get<std::string>()))
            spctx.fail("names unknown scene '" + n.get<std::string>() + "'");
          names.push_back(n.get<std::string>());
        }
        ds.splits[it.key()] = std::move(names);
      }
    }
  } catch (const json::exception& e) {
    throw Error(file, std::string("malformed info file: ") + e.what());
  }

  // Every listed frame must exist on disk: a dataset with holes fails here, not mid-training.
  for (const auto& scene : ds.scenes)
    for (size_t i = 0; i < scene.frames.size(); ++i) {
      fs::path labels = frame_labels_path(root, scene, scene.frames[i]);
      if (!fs::is_regular_file(labels, ec))
        throw Error(labels.string(), "missing on disk: frame " + std::to_string(i) + " of scene " +
                                         scene.name + " is listed in " + kDatasetInfoFile);
    }
  return ds;
}

void write_dataset_info(const Dataset& dataset, const fs::path& root) {
  const fs::path info_path = root / kDatasetInfoFile;
  const std::string file = info_path.string();
  std::unordered_set<std::string> scene_names;
  // Written by hand around compact per-frame objects: one frame per line keeps a
  // nuScenes-sized file both small and greppable.
  std::string scenes_text;
  for (const auto& scene : dataset.scenes) {
    Context sctx{&file, "scene " + scene.name};
    check_name(scene.name, sctx, "scene name");
    if (!scene_names.insert(scene.name).second) sctx.fail("duplicate scene name");
    scenes_text += scenes_text.empty() ? "\n" : ",\n";
    scenes_text += "  {\"name\": " + json(scene.name).dump() + ", \"frames\": [";
    for (size_t i = 0; i < scene.frames.size(); ++i) {
      const Frame& f = scene.frames[i];
      const std::string where = file + ": scene " + scene.name + " frame " + std::to_string(i);
      check_name(f.token, sctx, "token");
      const Eigen::Vector3d t = f.ego_to_global.translation();
      const Eigen::Quaterniond q(f.ego_to_global.linear());
      if (!t.allFinite() || !q.coeffs().allFinite() || !std::isfinite(f.timestamp) ||
          !std::isfinite(f.ego_speed))
        throw Error(where, "NaN in the ego pose, timestamp or speed");
      json agents = json::array();
      for (const auto& a : f.agents) agents.push_back(write_agent(a, where));
      json frame = {{"token", f.token},
                    {"timestamp", round_to(f.timestamp, 1e6)},
                    {"ego_to_global",
                     {{"translation", {t.x(), t.y(), t.z()}},
                      {"rotation", {round_to(q.w(), 1e12), round_to(q.x(), 1e12), round_to(q.y(), 1e12), round_to(q.z(), 1e12)}}}},
                    {"ego_speed", round_m(f.ego_speed)},
                    {"command", std::string(command_name(f.command))}};
      if (!f.ego_future.points.empty()) frame["ego_future"] = write_trajectory(f.ego_future, where);
      frame["agents"] = std::move(agents);
      scenes_text += (i ? ",\n    " : "\n    ") + frame.dump();
    }
    scenes_text += scene.frames.empty() ? "]}" : "\n  ]}";
  }
  json splits = json::object();
  for (const auto& [name, members] : dataset.splits) {
    for (const auto& m : members)
      if (!scene_names.count(m))
        throw Error(file, "split '" + name + "' names unknown scene '" + m + "'");
    splits[name] = members;
  }
  std::string text = "{\"format\": \"" + std::string(kFormatName) +
                     "\", \"version\": " + std::to_string(kFormatVersion) +
                     ",\n \"splits\": " + splits.dump() + ",\n \"scenes\": [" + scenes_text +
                     (scenes_text.empty() ? "]\n}\n" : "\n ]\n}\n");
  write_text_atomic(info_path, text);
}

}  // namespace occ
