// The dataset info file occ_infos.json (schema in docs/DATA.md): the file, its scenes and splits,
// and frames in our dialect (ego frame, cumulative trajectories). Frames in the VAD/OccWorld
// dialect (LiDAR frame, per-step offsets) are converted by vad_infos.cpp, so that real nuScenes
// infos read like generated ones.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <exception>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <unordered_set>

#include <simdjson.h>
#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/info_derive.h"
#include "scenes/info_json_fields.h"
#include "scenes/occ3d_io.h"
#include "scenes/vad_infos.h"

namespace occ {
namespace fs = std::filesystem;
using nlohmann::json;  // the writer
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

Trajectory read_trajectory(Value v, const Context& ctx) {
  Trajectory tr;
  tr.frame = CoordFrame::Ego;
  simdjson::dom::object obj;
  if (v.get_object().get(obj)) ctx.fail("a trajectory must be an object");
  std::optional<Value> frame, points, valid;
  for (const auto field : obj) {
    const std::string_view k = field.key;
    std::optional<Value>* slot = k == "points"  ? &points
                                 : k == "valid" ? &valid
                                 : k == "frame" ? &frame
                                                : nullptr;
    if (slot && !*slot) *slot = field.value;
  }
  if (frame && !(frame->is_string() && as_string(*frame) == "ego"))
    ctx.fail("trajectories in the info file must be in the ego frame");
  if (!points) ctx.fail("missing field 'points'");
  simdjson::dom::array rows;
  if (points->get_array().get(rows)) ctx.fail("points must be a list");
  Value first;
  if (!rows.at(0).get(first) && first.is_array()) {  // [[x, y], ...], as write_trajectory writes
    tr.points.reserve(rows.size());
    for (Value r : rows) {
      double xy[2];
      numbers_into(r, xy, 2, ctx, "points");
      tr.points.emplace_back(xy[0], xy[1]);
    }
  } else {  // flat [x, y, ...]
    const Matrix m = matrix(*points, 0, 2, ctx, "points");
    for (size_t r = 0; r < m.rows; ++r) tr.points.emplace_back(m[r][0], m[r][1]);
  }
  const size_t n = tr.points.size();
  if (n && n != size_t(kFutureSteps))
    ctx.fail("trajectory has " + std::to_string(n) + " points, expected " +
             std::to_string(kFutureSteps) + " (or none)");
  tr.valid = valid ? flags(*valid, n, ctx, "valid") : std::vector<bool>(n, true);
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

AgentBox read_agent(Value a, const Context& ctx) {
  AgentBox box;
  simdjson::dom::object obj;
  if (a.get_object().get(obj)) ctx.fail("agent must be an object");
  // One pass over the fields (a nuScenes-sized file has a million agents; a lookup per field
  // would compare every key again). The first of duplicate keys wins, as with a lookup.
  std::optional<Value> track, category, status, derived, center, size, yaw, velocity, future;
  for (const auto field : obj) {
    const std::string_view k = field.key;
    std::optional<Value>* slot = k == "track_id"         ? &track
                                 : k == "category"       ? &category
                                 : k == "status"         ? &status
                                 : k == "status_derived" ? &derived
                                 : k == "center"         ? &center
                                 : k == "size"           ? &size
                                 : k == "yaw"            ? &yaw
                                 : k == "velocity"       ? &velocity
                                 : k == "future"         ? &future
                                                         : nullptr;
    if (slot && !*slot) *slot = field.value;
  }
  box.track_id = track ? int(finite_number(*track, ctx, "track_id")) : -1;
  std::string_view category_text;
  if (!category) ctx.fail("missing field 'category'");
  if (category->get_string().get(category_text)) ctx.fail("'category' must be a string");
  auto cat = parse_category(category_text);
  if (!cat) ctx.fail("unknown category '" + std::string(category_text) + "'");
  box.category = *cat;
  std::string_view status_text;
  if (status && status->get_string().get(status_text))
    ctx.fail(std::string("'status' must be a string, found ") + type_name(*status));
  auto st = parse_status(status_text);
  if (!st) ctx.fail("unknown status '" + std::string(status_text) + "'");
  box.status = *st;
  if (derived) {
    bool d;
    if (derived->get_bool().get(d)) ctx.fail("'status_derived' must be true or false");
    box.status_derived = d;
  }
  if (!center) ctx.fail("missing field 'center'");
  if (!size) ctx.fail("missing field 'size'");
  if (!yaw) ctx.fail("missing field 'yaw'");
  double c[3], sz[3];
  numbers_into(*center, c, 3, ctx, "center");
  numbers_into(*size, sz, 3, ctx, "size");
  if (sz[0] <= 0 || sz[1] <= 0 || sz[2] <= 0) ctx.fail("size must be positive");
  box.center_ego = Eigen::Vector3d(c[0], c[1], c[2]);
  box.size = Eigen::Vector3d(sz[0], sz[1], sz[2]);
  box.yaw_ego = finite_number(*yaw, ctx, "yaw");
  // null = unknown velocity (write_agent); a missing field is 0 as in earlier files.
  if (velocity && velocity->is_null()) {
    box.velocity_known = false;
  } else if (velocity) {
    double v[2];
    numbers_into(*velocity, v, 2, ctx, "velocity");
    box.velocity_ego = Eigen::Vector2d(v[0], v[1]);
  }
  if (future) box.future = read_trajectory(*future, ctx.field(".future"));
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

Frame read_native_frame(Value f, const Context& ctx) {
  Frame frame;
  frame.token = string_field(f, "token", ctx);
  frame.timestamp = finite_number(require(f, "timestamp", ctx), ctx, "timestamp");
  const Value pose = require(f, "ego_to_global", ctx);
  const Context pctx = ctx.field(".ego_to_global");
  frame.ego_to_global =
      pose_from(numbers(require(pose, "translation", pctx), 3, pctx, "ego_to_global translation"),
                numbers(require(pose, "rotation", pctx), 4, pctx, "ego_to_global rotation"), pctx);
  auto speed = find(f, "ego_speed");
  frame.ego_speed = speed ? finite_number(*speed, ctx, "ego_speed") : 0;
  // Written only when not "recorded"; a frame with neither field gets its speed from the poses.
  frame.ego_speed_source = speed ? EgoSpeedSource::Recorded : EgoSpeedSource::Unknown;
  if (auto src_json = find(f, "ego_speed_source")) {
    auto parsed = parse_speed_source(src_json->is_string() ? as_string(*src_json) : "");
    if (!parsed) ctx.fail("unknown ego_speed_source '" + dump(*src_json) + "'");
    frame.ego_speed_source = *parsed;
  }
  if (auto cmd_json = find(f, "command")) {
    auto cmd = parse_command(cmd_json->is_string() ? as_string(*cmd_json) : "");
    if (!cmd)
      ctx.fail("unknown command '" + dump(*cmd_json) +
               "' (expected \"turn right\", \"turn left\" or \"go straight\")");
    frame.command = *cmd;
  }
  if (auto future = find(f, "ego_future"))
    frame.ego_future = read_trajectory(*future, ctx.field(".ego_future"));
  if (auto agents = find(f, "agents")) {
    if (!agents->is_array()) ctx.fail("'agents' must be a list");
    const simdjson::dom::array list = array_of(*agents);
    frame.agents.reserve(list.size());
    size_t i = 0;
    for (Value a : list) frame.agents.push_back(read_agent(a, ctx.item(".agents", i++)));
  }
  return frame;
}

// ---- The file ---------------------------------------------------------------------------------

// Top-level fields as raw JSON text pointing into the loaded file. One On-Demand pass over the
// file finds them and splits `scenes` into one text per scene; each scene is then parsed into a
// DOM of its own (a few hundred kB, parser memory reused), which keeps random access to fields
// for the dialects without a DOM of the whole file (about 10x its size in memory for a
// nuScenes-sized file, and slower to build than this file is to read).
struct RawInfoFile {
  std::optional<std::string_view> format, version, box_format, splits;
  bool has_scenes = false;
  std::optional<std::string_view> scenes_not_a_list;  // the value, when `scenes` is no array
  std::vector<std::string_view> scenes;
};

// The raw JSON text of any On-Demand value (simdjson has raw_json for objects and arrays only).
simdjson::simdjson_result<std::string_view> raw_json(simdjson::ondemand::value v) {
  simdjson::ondemand::json_type type;
  if (auto e = v.type().get(type)) return e;
  if (type == simdjson::ondemand::json_type::object) {
    simdjson::ondemand::object o;
    if (auto e = v.get_object().get(o)) return e;
    return o.raw_json();
  }
  if (type == simdjson::ondemand::json_type::array) {
    simdjson::ondemand::array a;
    if (auto e = v.get_array().get(a)) return e;
    return a.raw_json();
  }
  return v.raw_json_token();
}

[[noreturn]] void invalid_json(const std::string& file, simdjson::error_code e,
                               std::string_view where = {}) {
  throw Error(file, "invalid JSON" + (where.empty() ? std::string() : " in " + std::string(where)) +
                        ": " + simdjson::error_message(e));
}

RawInfoFile split_info_file(simdjson::ondemand::parser& parser, const simdjson::padded_string& text,
                            const std::string& file, const Context& top) {
  using namespace simdjson;
  RawInfoFile raw;
  ondemand::document doc;
  if (auto e = parser.iterate(text).get(doc)) invalid_json(file, e);
  ondemand::json_type type;
  if (auto e = doc.type().get(type)) invalid_json(file, e);
  if (type != ondemand::json_type::object) top.fail("the info file must hold a JSON object");
  ondemand::object obj;
  if (auto e = doc.get_object().get(obj)) invalid_json(file, e);
  for (auto field_result : obj) {
    ondemand::field field;
    if (auto e = std::move(field_result).get(field)) invalid_json(file, e);
    std::string_view key;
    if (auto e = field.unescaped_key().get(key)) invalid_json(file, e);
    ondemand::value value = field.value();
    std::optional<std::string_view>* slot = key == "format"       ? &raw.format
                                            : key == "version"    ? &raw.version
                                            : key == "box_format" ? &raw.box_format
                                            : key == "splits"     ? &raw.splits
                                                                  : nullptr;
    if (slot) {
      std::string_view v;
      if (auto e = raw_json(value).get(v)) invalid_json(file, e);
      *slot = v;
    } else if (key == "scenes") {
      raw.has_scenes = true;
      if (auto e = value.type().get(type)) invalid_json(file, e);
      if (type != ondemand::json_type::array) {
        std::string_view v;
        if (auto e = raw_json(value).get(v)) invalid_json(file, e);
        raw.scenes_not_a_list = v;
        continue;
      }
      ondemand::array scenes;
      if (auto e = value.get_array().get(scenes)) invalid_json(file, e);
      for (auto scene_result : scenes) {
        ondemand::value scene;
        std::string_view v;
        if (auto e = std::move(scene_result).get(scene)) invalid_json(file, e, "'scenes'");
        if (auto e = raw_json(scene).get(v)) invalid_json(file, e, "'scenes'");
        raw.scenes.push_back(v);
      }
    }
    // Other fields are skipped unread, as the DOM reader ignored them.
  }
  const char* rest;
  if (!doc.current_location().get(rest))  // still in bounds: something follows the object
    throw Error(file, "invalid JSON: content after the top-level object");
  return raw;
}

// Parses a piece of the file's text (inside `text`, whose padding makes it safe to read past).
Value parse_piece(simdjson::dom::parser& parser, std::string_view piece, const std::string& file,
                  const std::string& where) {
  Value v;
  if (auto e = parser.parse(piece.data(), piece.size(), false).get(v)) invalid_json(file, e, where);
  return v;
}

// One scene of the file, read by a worker thread: everything that concerns the scene alone. An
// error is kept (with the frames read before it) for read_dataset to raise in file order.
struct SceneRead {
  Scene scene;
  bool named = false;               // scene.name was read (and is a valid folder name)
  std::exception_ptr error;         // the scene's first error
  size_t missing_frame = SIZE_MAX;  // the first frame whose labels.npz is not on disk
};

void read_scene(simdjson::dom::parser& parser, std::string_view text, size_t s, const Context& top,
                BoxFormat box_format, const fs::path& root, SceneRead& out) {
  const std::string& file = *top.file;
  Scene& scene = out.scene;
  try {
    Context sctx = top.at(".scenes[" + std::to_string(s) + "]");
    const Value scene_json = parse_piece(parser, text, file, sctx.full_path());
    if (!scene_json.is_object()) sctx.fail("a scene must be an object");
    scene.name = string_field(scene_json, "name", sctx);
    check_name(scene.name, sctx, "scene name");
    out.named = true;
    sctx = top.at(".scenes[" + std::to_string(s) + "] (" + scene.name + ")");
    const Value frames = require(scene_json, "frames", sctx);
    if (!frames.is_array()) sctx.fail("'frames' must be a list");
    const simdjson::dom::array list = array_of(frames);
    scene.frames.reserve(list.size());
    VadSceneState vad;
    // Per frame: what the info leaves for info_derive.h to fill in.
    std::vector<bool> derive_speed, derive_status;
    size_t i = 0;
    for (Value f : list) {
      Context fctx = sctx.at(".frames[" + std::to_string(i) + "]");
      if (!f.is_object()) fctx.fail("frame must be an object");
      if (auto token = find(f, "token"); token && token->is_string())
        fctx = sctx.at(".frames[" + std::to_string(i) + "] (token " + as_string(*token) + ")");
      Frame frame;
      if (has(f, "ego_to_global")) {
        frame = read_native_frame(f, fctx);
        derive_speed.push_back(!has(f, "ego_speed") && !has(f, "ego_speed_source"));
        derive_status.push_back(false);
      } else if (has(f, "ego2global_translation")) {
        VadGaps gaps;
        frame = read_vad_frame(f, box_format, vad, fctx, gaps);
        derive_speed.push_back(gaps.speed);
        derive_status.push_back(gaps.statuses);
      } else {
        fctx.fail("frame has neither 'ego_to_global' nor the VAD field 'ego2global_translation'");
      }
      check_name(frame.token, fctx, "token");
      if (!scene.frames.empty() && !(frame.timestamp > scene.frames.back().timestamp))
        fctx.fail("frames are not in time order (timestamp " + std::to_string(frame.timestamp) +
                  " s after " + std::to_string(scene.frames.back().timestamp) + " s)");
      scene.frames.push_back(std::move(frame));
      ++i;
    }
    derive_ego_speeds(scene, derive_speed);
    derive_statuses(scene, derive_status);
    std::error_code ec;
    for (size_t k = 0; k < scene.frames.size(); ++k)
      if (!fs::is_regular_file(frame_labels_path(root, scene, scene.frames[k]), ec)) {
        out.missing_frame = k;
        break;
      }
  } catch (...) {
    out.error = std::current_exception();
  }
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
  simdjson::padded_string text;
  if (simdjson::padded_string::load(file).get(text))
    throw Error(file, "cannot read the file (" + std::string(std::strerror(errno)) + ")");

  Dataset ds;
  ds.root = root.string();
  Context top{&file, "$"};
  simdjson::ondemand::parser ondemand;
  const RawInfoFile raw = split_info_file(ondemand, text, file, top);
  simdjson::dom::parser parser;

  if (raw.format) {
    Value v = parse_piece(parser, *raw.format, file, "'format'");
    if (!v.is_string() || as_string(v) != kFormatName)
      top.fail("'format' is " + dump(v) + ", expected \"" + kFormatName + "\"");
  }
  if (raw.version) {
    Value v = parse_piece(parser, *raw.version, file, "'version'");
    int64_t version;
    if (v.get_int64().get(version) || version > kFormatVersion)
      top.fail("'version' " + dump(v) + " is newer than this reader (" +
               std::to_string(kFormatVersion) + ")");
  }
  BoxFormat box_format = BoxFormat::WlhSecond;
  if (raw.box_format) {
    Value v = parse_piece(parser, *raw.box_format, file, "'box_format'");
    const std::string f = v.is_string() ? as_string(v) : "";
    if (f == "wlh_second")
      box_format = BoxFormat::WlhSecond;
    else if (f == "lwh")
      box_format = BoxFormat::Lwh;
    else
      top.fail("'box_format' must be \"wlh_second\" or \"lwh\"");
  }

  if (!raw.has_scenes) top.fail("missing field 'scenes'");
  if (raw.scenes_not_a_list) top.fail("'scenes' must be a list");
  // The scenes are converted on all cores (each worker takes the next scene and has a parser of
  // its own); what spans scenes (unique names and tokens) is checked afterwards in file order, so
  // the error raised for a bad file does not depend on the threads.
  std::vector<SceneRead> reads(raw.scenes.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    simdjson::dom::parser parser;
    for (size_t s; (s = next.fetch_add(1)) < reads.size();)
      read_scene(parser, raw.scenes[s], s, top, box_format, root, reads[s]);
  };
  const size_t threads =
      std::min<size_t>({std::max(1u, std::thread::hardware_concurrency()), 8, reads.size()});
  {
    std::vector<std::thread> pool;
    try {
      while (pool.size() + 1 < threads) pool.emplace_back(work);
    } catch (const std::system_error&) {
      // No more threads to be had: the ones started and this one do the work.
    }
    work();
    for (std::thread& t : pool) t.join();
  }
  std::unordered_set<std::string_view> scene_names, tokens;
  for (size_t s = 0; s < reads.size(); ++s) {
    SceneRead& r = reads[s];
    const Context sctx = top.at(".scenes[" + std::to_string(s) + "] (" + r.scene.name + ")");
    if (r.named && !scene_names.insert(r.scene.name).second) sctx.fail("duplicate scene name");
    for (size_t i = 0; i < r.scene.frames.size(); ++i)
      if (!tokens.insert(r.scene.frames[i].token).second)
        sctx.at(".frames[" + std::to_string(i) + "] (token " + r.scene.frames[i].token + ")")
            .fail("duplicate sample token");
    if (r.error) std::rethrow_exception(r.error);
  }
  if (raw.splits) {
    const Value splits = parse_piece(parser, *raw.splits, file, "'splits'");
    if (!splits.is_object()) top.fail("'splits' must map split names to lists of scene names");
    for (auto [key, members] : object_of(splits)) {
      const std::string split(key);
      Context spctx = top.at(".splits." + split);
      if (!members.is_array()) spctx.fail("a split must be a list of scene names");
      std::vector<std::string> names;
      for (Value n : array_of(members)) {
        if (!n.is_string()) spctx.fail("scene names must be strings");
        std::string name = as_string(n);
        if (!scene_names.count(name)) spctx.fail("names unknown scene '" + name + "'");
        names.push_back(std::move(name));
      }
      ds.splits[split] = std::move(names);
    }
  }

  // Every listed frame must exist on disk: a dataset with holes fails here, not mid-training (the
  // workers looked; the first hole in file order is reported).
  for (const SceneRead& r : reads)
    if (r.missing_frame != SIZE_MAX) {
      const size_t i = r.missing_frame;
      throw Error(frame_labels_path(root, r.scene, r.scene.frames[i]).string(),
                  "missing on disk: frame " + std::to_string(i) + " of scene " + r.scene.name +
                      " is listed in " + kDatasetInfoFile);
    }
  // Moved only now: scene_names and tokens point into the scenes' strings.
  ds.scenes.reserve(reads.size());
  for (SceneRead& r : reads) ds.scenes.push_back(std::move(r.scene));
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
