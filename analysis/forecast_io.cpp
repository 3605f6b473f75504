#include "analysis/forecast_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/json_limits.h"
#include "scenes/npy.h"

namespace occ {
namespace {

constexpr const char* kFormatName = "occ-forecast";
constexpr int kFormatVersion = 1;

std::string shape_string(const std::vector<size_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

std::filesystem::path forecast_sample_path(const std::filesystem::path& forecast_dir,
                                           const std::string& scene, const std::string& token) {
  return forecast_dir / scene / token / kForecastSampleFile;
}

void write_forecast_manifest(const std::filesystem::path& forecast_dir, const ForecastManifest& m) {
  nlohmann::ordered_json j;
  j["format"] = kFormatName;
  j["version"] = kFormatVersion;
  j["method"] = m.method;
  j["horizon"] = m.horizon;
  j["step_seconds"] = m.step_seconds;
  j["history_frames"] = m.history_frames;
  j["grid"] = {{"shape", {m.grid.nx, m.grid.ny, m.grid.nz}},
               {"voxel_size", m.grid.voxel_size},
               {"origin", {m.grid.origin.x(), m.grid.origin.y(), m.grid.origin.z()}}};
  j["semantics_frame"] = "ego frame of each future sample (x forward, y left, z up)";
  j["trajectory_frame"] = "ego frame of the last observed sample (x forward, y left), cumulative";
  j["dataset"] = m.dataset;
  j["split"] = m.split;
  j["notes"] = m.notes;
  write_text_atomic(forecast_dir / kForecastManifestFile, j.dump(2) + "\n");
}

ForecastManifest read_forecast_manifest(const std::filesystem::path& forecast_dir) {
  const std::filesystem::path path = forecast_dir / kForecastManifestFile;
  const std::string where = path.string();
  if (!std::filesystem::exists(path))
    throw Error(where, "no forecast manifest (is this a forecast folder written by occ forecast?)");
  return parse_forecast_manifest(read_json_file(path), where);
}

namespace {

// An integer field; a float or out-of-range value is an error (nlohmann's get<int> would convert
// 1e20 with undefined behaviour).
int int_value(const nlohmann::json& v, const char* key, const std::string& where) {
  if (!v.is_number_integer() || v.get<int64_t>() < INT32_MIN || v.get<int64_t>() > INT32_MAX)
    throw Error(where, std::string("\"") + key + "\" must be an integer, found " + v.dump());
  return int(v.get<int64_t>());
}

}  // namespace

ForecastManifest parse_forecast_manifest(std::string_view text, const std::string& where) {
  check_json_limits(text, where);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw Error(where, "the manifest must be a JSON object");
  ForecastManifest m;
  try {
    if (j.value("format", std::string()) != kFormatName)
      throw Error(where, "\"format\" is not \"" + std::string(kFormatName) + "\"");
    if (!j.contains("version") || !j["version"].is_number_integer() ||
        j["version"].get<int64_t>() != kFormatVersion)
      throw Error(where, "unsupported forecast format version");
    m.method = j.at("method").get<std::string>();
    m.horizon = int_value(j.at("horizon"), "horizon", where);
    m.step_seconds = j.value("step_seconds", kStepSeconds);
    if (j.contains("history_frames"))
      m.history_frames = int_value(j["history_frames"], "history_frames", where);
    if (j.contains("grid")) {
      const auto& g = j["grid"];
      const auto& shape = g.at("shape");
      const auto origin = g.at("origin").get<std::vector<float>>();
      if (!shape.is_array() || shape.size() != 3 || origin.size() != 3)
        throw Error(where, "grid shape/origin need 3 values");
      m.grid.nx = int_value(shape[0], "grid.shape", where);
      m.grid.ny = int_value(shape[1], "grid.shape", where);
      m.grid.nz = int_value(shape[2], "grid.shape", where);
      m.grid.voxel_size = g.at("voxel_size").get<float>();
      m.grid.origin = Eigen::Vector3f(origin[0], origin[1], origin[2]);
    }
    m.dataset = j.value("dataset", std::string());
    m.split = j.value("split", std::string());
    m.notes = j.value("notes", std::string());
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, std::string("bad manifest field: ") + e.what());
  }
  if (m.horizon <= 0 || m.horizon > 64) throw Error(where, "horizon must be 1..64");
  if (m.grid.nx <= 0 || m.grid.ny <= 0 || m.grid.nz <= 0)
    throw Error(where, "grid shape must be positive");
  if (m.grid.nx > kMaxForecastGridAxis || m.grid.ny > kMaxForecastGridAxis ||
      m.grid.nz > kMaxForecastGridAxis)
    throw Error(where, "grid shape is over the limit of " + std::to_string(kMaxForecastGridAxis) +
                           " voxels per axis");
  if (!(m.grid.voxel_size > 0) || !std::isfinite(m.grid.voxel_size) || !m.grid.origin.allFinite() ||
      !std::isfinite(m.step_seconds))
    throw Error(where, "grid voxel_size, origin and step_seconds must be finite (voxel_size > 0)");
  return m;
}

void write_forecast(const std::filesystem::path& forecast_dir, const Forecast& f) {
  const std::filesystem::path path = forecast_sample_path(forecast_dir, f.scene, f.token);
  const std::string where = path.string();
  if (f.steps.empty()) throw Error(where, "forecast has no steps");
  const GridSpec spec = f.steps.front().spec;
  const size_t count = spec.count();
  const size_t steps = f.steps.size();
  if (f.ego_trajectory.points.size() != steps)
    throw Error(where, "trajectory has " + std::to_string(f.ego_trajectory.points.size()) +
                           " waypoints but the forecast has " + std::to_string(steps) + " steps");
  if (f.ego_trajectory.frame != CoordFrame::Ego)
    throw Error(where, "forecast trajectories are stored in the ego frame");

  NpyArray sem;
  sem.descr = "|u1";
  sem.shape = {steps, size_t(spec.nx), size_t(spec.ny), size_t(spec.nz)};
  sem.data.resize(steps * count);
  for (size_t t = 0; t < steps; ++t) {
    const OccupancyGrid& g = f.steps[t];
    if (g.spec != spec) throw Error(where, "forecast steps have different grid layouts");
    g.validate(where + " step " + std::to_string(t));
    std::memcpy(sem.data.data() + t * count, g.semantics.data(), count);
  }

  NpyArray traj;  // (T, 2) float32
  traj.descr = "<f4";
  traj.shape = {steps, 2};
  traj.data.resize(steps * 2 * sizeof(float));
  for (size_t t = 0; t < steps; ++t) {
    const float xy[2] = {float(f.ego_trajectory.points[t].x()),
                         float(f.ego_trajectory.points[t].y())};
    if (!std::isfinite(xy[0]) || !std::isfinite(xy[1]))
      throw Error(where, "trajectory waypoint " + std::to_string(t) + " is not finite");
    std::memcpy(traj.data.data() + t * 2 * sizeof(float), xy, sizeof(xy));
  }
  write_npz(path, {{"semantics", std::move(sem)}, {"ego_traj", std::move(traj)}}, true);
}

namespace {

Forecast forecast_from_members(std::map<std::string, NpyArray> members, int horizon,
                               const GridSpec& grid, const std::string& where) {
  auto member = [&](const char* name) -> NpyArray& {
    auto it = members.find(name);
    if (it == members.end()) throw Error(where, std::string("missing member ") + name + ".npy");
    return it->second;
  };
  NpyArray& sem = member("semantics");
  if (sem.descr != "|u1" && sem.descr != "<u1" && sem.descr != "|b1")
    throw Error(where, "semantics.npy has dtype " + sem.descr + ", expected |u1 (uint8)");
  const std::vector<size_t> want = {size_t(horizon), size_t(grid.nx), size_t(grid.ny),
                                    size_t(grid.nz)};
  if (sem.shape != want) {
    if (sem.shape.size() == 4 && sem.shape[0] != size_t(horizon) &&
        std::vector<size_t>(sem.shape.begin() + 1, sem.shape.end()) ==
            std::vector<size_t>(want.begin() + 1, want.end()))
      throw Error(where, "semantics.npy has " + std::to_string(sem.shape[0]) + " steps, expected " +
                             std::to_string(horizon));
    throw Error(where, "semantics.npy has shape " + shape_string(sem.shape) + ", expected " +
                           shape_string(want));
  }
  if (sem.fortran_order) throw Error(where, "semantics.npy is Fortran-ordered; expected C order");
  if (sem.data.size() != sem.element_count()) throw Error(where, "semantics.npy is truncated");

  NpyArray& traj = member("ego_traj");
  if (traj.shape != std::vector<size_t>{size_t(horizon), 2})
    throw Error(where, "ego_traj.npy has shape " + shape_string(traj.shape) + ", expected (" +
                           std::to_string(horizon) + ", 2)");
  if (traj.descr != "<f4" && traj.descr != "<f8")
    throw Error(where, "ego_traj.npy has dtype " + traj.descr + ", expected <f4 (float32)");
  if (traj.data.size() != traj.element_count() * traj.item_size())
    throw Error(where, "ego_traj.npy is truncated");

  Forecast f;
  const size_t count = grid.count();
  f.steps.resize(size_t(horizon));
  for (int t = 0; t < horizon; ++t) {
    OccupancyGrid& g = f.steps[size_t(t)];
    g.spec = grid;
    g.semantics.assign(sem.data.begin() + ptrdiff_t(size_t(t) * count),
                       sem.data.begin() + ptrdiff_t(size_t(t + 1) * count));
    // A vectorisable max first; the exact voxel is located only when something is wrong.
    uint8_t top = 0;
    for (uint8_t v : g.semantics) top = std::max(top, v);
    if (top > kFree) g.validate(where + " (semantics step " + std::to_string(t) + ")");
  }
  f.ego_trajectory.frame = CoordFrame::Ego;
  const bool f64 = traj.descr == "<f8";
  for (int t = 0; t < horizon; ++t) {
    double xy[2];
    for (int a = 0; a < 2; ++a) {
      const size_t k = size_t(t) * 2 + size_t(a);
      if (f64) {
        std::memcpy(&xy[a], traj.data.data() + k * 8, 8);
      } else {
        float v;
        std::memcpy(&v, traj.data.data() + k * 4, 4);
        xy[a] = v;
      }
    }
    if (!std::isfinite(xy[0]) || !std::isfinite(xy[1]))
      throw Error(where, "ego_traj waypoint " + std::to_string(t) + " is not finite");
    f.ego_trajectory.points.emplace_back(xy[0], xy[1]);
    f.ego_trajectory.valid.push_back(true);
  }
  return f;
}

}  // namespace

Forecast read_forecast_file(const std::filesystem::path& path, int horizon, const GridSpec& grid) {
  const std::string where = path.string();
  if (!std::filesystem::exists(path)) throw Error(where, "forecast file is missing");
  return forecast_from_members(read_npz(path), horizon, grid, where);  // names the file on damage
}

Forecast parse_forecast(const void* bytes, size_t size, const std::string& where, int horizon,
                        const GridSpec& grid) {
  return forecast_from_members(parse_npz(bytes, size, where), horizon, grid, where);
}

Forecast read_forecast(const std::filesystem::path& forecast_dir, const std::string& scene,
                       const std::string& token, int horizon, const GridSpec& grid) {
  Forecast f = read_forecast_file(forecast_sample_path(forecast_dir, scene, token), horizon, grid);
  f.scene = scene;
  f.token = token;
  return f;
}

}  // namespace occ
