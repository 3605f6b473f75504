// Forecasts as files: what a forecaster (the world model or a baseline) predicts for one sample,
// stored beside the dataset so that `occ eval`, `occ video` and numpy all read the same thing.
//
// Layout (docs/DATA.md, "Forecasts on disk"):
//   <forecast_dir>/forecast.json                      manifest: method, horizon, grid, frames
//   <forecast_dir>/<scene>/<token>/forecast.npz       one sample (token = the last observed frame)
//     semantics  (T, 200, 200, 16) uint8   class ids 0..17; step t is the frame at (t + 1) * 0.5 s,
//                                          in the ego frame of THAT future sample (as Occ3D's
//                                          ground truth of that frame is)
//     ego_traj   (T, 2) float32           cumulative (x, y) waypoints in metres, ego frame of the
//                                          CURRENT sample (x forward, y left), step t at (t+1) 0.5
//                                          s
// T = the manifest's horizon (6 in the OccWorld protocol).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ {

constexpr const char* kForecastManifestFile = "forecast.json";
constexpr const char* kForecastSampleFile = "forecast.npz";

struct ForecastManifest {
  std::string method;          // "copy", "warp", "occllama", ...
  int horizon = kFutureSteps;  // future steps per sample
  double step_seconds = kStepSeconds;
  int history_frames = 5;  // observed frames incl. the current one (2 s, FACTS.md section 3)
  GridSpec grid;           // the forecast grids' layout
  std::string dataset;     // the dataset root it was made from (informational)
  std::string split;       // the split it covers (informational)
  std::string notes;       // free text: options of the method, model checkpoint, ...
};

// One sample's forecast.
struct Forecast {
  std::string scene;                 // scene name
  std::string token;                 // sample token of the last observed frame
  std::vector<OccupancyGrid> steps;  // horizon grids; step t in the ego frame of future frame t+1
  Trajectory ego_trajectory;         // horizon cumulative waypoints, ego frame of `token`
};

// <forecast_dir>/<scene>/<token>/forecast.npz
std::filesystem::path forecast_sample_path(const std::filesystem::path& forecast_dir,
                                           const std::string& scene, const std::string& token);

// Writes forecast.json atomically.
void write_forecast_manifest(const std::filesystem::path& forecast_dir, const ForecastManifest& m);
// Reads and checks forecast.json; errors name the file.
ForecastManifest read_forecast_manifest(const std::filesystem::path& forecast_dir);
// The same from the manifest's text; `where` names it in errors.
ForecastManifest parse_forecast_manifest(std::string_view text, const std::string& where);
// Largest grid axis a manifest may declare (Occ3D's is 200).
constexpr int kMaxForecastGridAxis = 4096;

// Writes one sample atomically (deflate, as numpy.savez_compressed). Throws occ::Error when the
// forecast's grids disagree with each other or the trajectory length differs from the step count.
void write_forecast(const std::filesystem::path& forecast_dir, const Forecast& forecast);

// Reads one sample and checks it against the expected horizon and grid: a missing file, a
// truncated archive, a missing member, a wrong dtype, grid shape or step count, a label > 17 or a
// non-finite waypoint each throw occ::Error naming the file.
Forecast read_forecast(const std::filesystem::path& forecast_dir, const std::string& scene,
                       const std::string& token, int horizon = kFutureSteps,
                       const GridSpec& grid = GridSpec::occ3d());
// Same, from an explicit file path (scene and token are left empty).
Forecast read_forecast_file(const std::filesystem::path& path, int horizon = kFutureSteps,
                            const GridSpec& grid = GridSpec::occ3d());
// Same, from an archive in memory; `where` names it in errors.
Forecast parse_forecast(const void* bytes, size_t size, const std::string& where,
                        int horizon = kFutureSteps, const GridSpec& grid = GridSpec::occ3d());

}  // namespace occ
