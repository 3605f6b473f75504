// The dataset info file occ_infos.json (schema in docs/DATA.md): the file, its scenes and splits,
// and frames in our dialect (ego frame, cumulative trajectories). Frames in the VAD/OccWorld
// dialect (LiDAR frame, per-step offsets) are converted by vad_infos.cpp, so that real nuScenes
// infos read like generated ones.
#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/info_derive.h"
#include "scenes/info_json_fields.h"
#include "scenes/occ3d_io.h"
#include "scenes/vad_infos.h"

namespace occ {
namespace fs = std::filesystem;
using nlohmann::json;
using namespace info_json;

namespace {

constexpr const char* kFormatName = "occ-infos";
constexpr int kFormatVersion = 1;

// Rounds stored lengths to 0.1 mm and angles to 1e-5 rad: the info file stays compact and
// nothing physical is lost. Dividing by the integer scale gives the shortest decimal (0.7, not
// 0.7000000000000001). Quaternions keep 12 decimals, so that reading and rewriting a file
// reproduces it byte for byte.
double round_to(double v, double scale) {
  return std::round(v * scale) / scale;
}
double round_m(double v) {
  return round_to(v, 1e4);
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
  box.track_id = a.contains("track_id") ? int(finite_number(a["track_id"], ctx, "track_id")) : -1;
  std::string category = string_field(a, "category", ctx);
  auto cat = parse_category(category);
  if (!cat) ctx.fail("unknown category '" + category + "'");
  box.category = *cat;
  std::string status = a.contains("status") ? a["status"].get<std::string>() : "";
  auto st = parse_status(status);
  if (!st) ctx.fail("unknown status '" + status + "'");
  box.status = *st;
  if (a.contains("status_derived")) {
    if (!a["status_derived"].is_boolean()) ctx.fail("'status_derived' must be true or false");
    box.status_derived = a["status_derived"].get<bool>();
  }
  auto c = numbers(require(a, "center", ctx), 3, ctx, "center");
  auto s = numbers(require(a, "size", ctx), 3, ctx, "size");
  if (s[0] <= 0 || s[1] <= 0 || s[2] <= 0) ctx.fail("size must be positive");
  box.center_ego = Eigen::Vector3d(c[0], c[1], c[2]);
  box.size = Eigen::Vector3d(s[0], s[1], s[2]);
  box.yaw_ego = finite_number(require(a, "yaw", ctx), ctx, "yaw");
  // null = unknown velocity (write_agent); a missing field is 0 as in earlier files.
  if (a.contains("velocity") && a["velocity"].is_null()) {
    box.velocity_known = false;
  } else {
    auto v = a.contains("velocity") ? numbers(a["velocity"], 2, ctx, "velocity")
                                    : std::vector<double>{0, 0};
    box.velocity_ego = Eigen::Vector2d(v[0], v[1]);
  }
  if (a.contains("future")) box.future = read_trajectory(a["future"], ctx.at(".future"));
  return box;
}

json write_agent(const AgentBox& b, const std::string& where) {
  if (!b.center_ego.allFinite() || !b.size.allFinite() || !std::isfinite(b.yaw_ego) ||
      (b.velocity_known && !b.velocity_ego.allFinite()))
    throw Error(where, "agent " + std::to_string(b.track_id) + " has a NaN value");
  json a = {
      {"track_id", b.track_id},
      {"category", std::string(category_name(b.category))},
      {"status", std::string(status_name(b.status))},
      {"center", {round_m(b.center_ego.x()), round_m(b.center_ego.y()), round_m(b.center_ego.z())}},
      {"size", {round_m(b.size.x()), round_m(b.size.y()), round_m(b.size.z())}},
      {"yaw", round_to(wrap_angle(b.yaw_ego), 1e5)},
      {"velocity", b.velocity_known ? json{round_m(b.velocity_ego.x()), round_m(b.velocity_ego.y())}
                                    : json(nullptr)}};
  // Written only when set, so files without derived statuses read and write as before.
  if (b.status_derived) a["status_derived"] = true;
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
  // Written only when not "recorded"; a frame with neither field gets its speed from the poses.
  frame.ego_speed_source =
      f.contains("ego_speed") ? EgoSpeedSource::Recorded : EgoSpeedSource::Unknown;
  if (f.contains("ego_speed_source")) {
    std::string src =
        f["ego_speed_source"].is_string() ? f["ego_speed_source"].get<std::string>() : "";
    auto parsed = parse_speed_source(src);
    if (!parsed) ctx.fail("unknown ego_speed_source '" + f["ego_speed_source"].dump() + "'");
    frame.ego_speed_source = *parsed;
  }
  if (f.contains("command")) {
    std::string c = f["command"].is_string() ? f["command"].get<std::string>() : "";
    auto cmd = parse_command(c);
    if (!cmd)
      ctx.fail("unknown command '" + f["command"].dump() +
               "' (expected \"turn right\", \"turn left\" or \"go straight\")");
    frame.command = *cmd;
  }
  if (f.contains("ego_future"))
    frame.ego_future = read_trajectory(f["ego_future"], ctx.at(".ego_future"));
  if (f.contains("agents")) {
    const json& agents = f["agents"];
    if (!agents.is_array()) ctx.fail("'agents' must be a list");
    for (size_t i = 0; i < agents.size(); ++i)
      frame.agents.push_back(read_agent(agents[i], ctx.at(".agents[" + std::to_string(i) + "]")));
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
    if (doc.contains("version") &&
        (!doc["version"].is_number_integer() || doc["version"].get<int>() > kFormatVersion))
      top.fail("'version' " + doc["version"].dump() + " is newer than this reader (" +
               std::to_string(kFormatVersion) + ")");
    BoxFormat box_format = BoxFormat::WlhSecond;
    if (doc.contains("box_format")) {
      if (doc["box_format"] == "wlh_second")
        box_format = BoxFormat::WlhSecond;
      else if (doc["box_format"] == "lwh")
        box_format = BoxFormat::Lwh;
      else
        top.fail("'box_format' must be \"wlh_second\" or \"lwh\"");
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
      // Per frame: what the info leaves for info_derive.h to fill in.
      std::vector<bool> derive_speed, derive_status;
      for (size_t i = 0; i < frames.size(); ++i) {
        const json& f = frames[i];
        Context fctx = sctx.at(".frames[" + std::to_string(i) + "]");
        if (!f.is_object()) fctx.fail("frame must be an object");
        if (f.contains("token") && f["token"].is_string())
          fctx = sctx.at(".frames[" + std::to_string(i) + "] (token " +
                         f["token"].get<std::string>() + ")");
        Frame frame;
        if (f.contains("ego_to_global")) {
          frame = read_native_frame(f, fctx);
          derive_speed.push_back(!f.contains("ego_speed") && !f.contains("ego_speed_source"));
          derive_status.push_back(false);
        } else if (f.contains("ego2global_translation")) {
          VadGaps gaps;
          frame = read_vad_frame(f, box_format, vad, fctx, gaps);
          derive_speed.push_back(gaps.speed);
          derive_status.push_back(gaps.statuses);
        } else {
          fctx.fail("frame has neither 'ego_to_global' nor the VAD field 'ego2global_translation'");
        }
        check_name(frame.token, fctx, "token");
        if (!tokens.insert(frame.token).second) fctx.fail("duplicate sample token");
        if (!scene.frames.empty() && !(frame.timestamp > scene.frames.back().timestamp))
          fctx.fail("frames are not in time order (timestamp " + std::to_string(frame.timestamp) +
                    " s after " + std::to_string(scene.frames.back().timestamp) + " s)");
        scene.frames.push_back(std::move(frame));
      }
      derive_ego_speeds(scene, derive_speed);
      derive_statuses(scene, derive_status);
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
                      {"rotation",
                       {round_to(q.w(), 1e12), round_to(q.x(), 1e12), round_to(q.y(), 1e12),
                        round_to(q.z(), 1e12)}}}},
                    {"ego_speed", round_m(f.ego_speed)}};
      if (f.ego_speed_source != EgoSpeedSource::Recorded)
        frame["ego_speed_source"] = std::string(speed_source_name(f.ego_speed_source));
      frame["command"] = std::string(command_name(f.command));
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
