// Forecast files: round trip, numpy readability, and every kind of bad input naming the file.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "analysis/forecast_io.h"
#include "scenes/error.h"
#include "scenes/npy.h"
#include "synthetic_world.h"

namespace occ {
namespace {

using testing::TempDir;

Forecast sample_forecast(int steps = 6) {
  Forecast f;
  f.scene = "scene-0001";
  f.token = "abc123";
  for (int t = 0; t < steps; ++t) {
    OccupancyGrid g = OccupancyGrid::empty();
    g.at(100 + t, 100, 2) = uint8_t(4);
    g.at(10, 20 + t, 0) = uint8_t(11);
    f.steps.push_back(g);
    f.ego_trajectory.points.emplace_back(2.5 * (t + 1), 0.1 * t);
    f.ego_trajectory.valid.push_back(true);
  }
  return f;
}

// Expects fn to throw an occ::Error whose message contains every needle.
template <class Fn>
void expect_error(Fn fn, std::initializer_list<std::string> needles) {
  try {
    fn();
    ADD_FAILURE() << "no error thrown";
  } catch (const Error& e) {
    for (const auto& n : needles)
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what() << " lacks " << n;
  }
}

TEST(ForecastIO, RoundTrip) {
  TempDir dir;
  const Forecast f = sample_forecast();
  write_forecast(dir.path(), f);
  const auto path = dir.path() / "scene-0001" / "abc123" / "forecast.npz";
  ASSERT_TRUE(std::filesystem::exists(path));
  const Forecast r = read_forecast(dir.path(), "scene-0001", "abc123");
  ASSERT_EQ(r.steps.size(), 6u);
  for (int t = 0; t < 6; ++t) {
    EXPECT_EQ(r.steps[size_t(t)].semantics, f.steps[size_t(t)].semantics);
    EXPECT_NEAR(r.ego_trajectory.points[size_t(t)].x(), 2.5 * (t + 1), 1e-6);
    EXPECT_NEAR(r.ego_trajectory.points[size_t(t)].y(), 0.1 * t, 1e-6);
  }
  EXPECT_EQ(r.scene, "scene-0001");
  // Members as documented.
  const auto members = read_npz(path);
  EXPECT_EQ(members.at("semantics").shape, (std::vector<size_t>{6, 200, 200, 16}));
  EXPECT_EQ(members.at("semantics").descr, "|u1");
  EXPECT_EQ(members.at("ego_traj").shape, (std::vector<size_t>{6, 2}));
  EXPECT_EQ(members.at("ego_traj").descr, "<f4");
}

TEST(ForecastIO, ManifestRoundTripAndErrors) {
  TempDir dir;
  ForecastManifest m;
  m.method = "warp";
  m.history_frames = 4;
  m.notes = "test";
  write_forecast_manifest(dir.path(), m);
  const ForecastManifest r = read_forecast_manifest(dir.path());
  EXPECT_EQ(r.method, "warp");
  EXPECT_EQ(r.horizon, 6);
  EXPECT_EQ(r.history_frames, 4);
  EXPECT_EQ(r.grid, GridSpec::occ3d());
  TempDir empty;
  expect_error([&] { read_forecast_manifest(empty.path()); }, {"forecast.json"});
  std::ofstream(empty.path() / "forecast.json") << "{\"format\": \"other\"}";
  expect_error([&] { read_forecast_manifest(empty.path()); }, {"forecast.json", "format"});
}

TEST(ForecastIO, WrongStepCountNamesFile) {
  TempDir dir;
  write_forecast(dir.path(), sample_forecast(4));
  expect_error([&] { read_forecast(dir.path(), "scene-0001", "abc123", 6); },
               {"forecast.npz", "4 steps", "expected 6"});
}

TEST(ForecastIO, WrongGridShapeNamesFile) {
  TempDir dir;
  const auto path = dir.path() / "s" / "t" / "forecast.npz";
  NpyArray sem = make_u8_array({6, 100, 100, 16}, std::vector<uint8_t>(6 * 100 * 100 * 16, 17));
  NpyArray traj;
  traj.descr = "<f4";
  traj.shape = {6, 2};
  traj.data.assign(48, 0);
  write_npz(path, {{"semantics", sem}, {"ego_traj", traj}});
  expect_error([&] { read_forecast(dir.path(), "s", "t"); },
               {path.string(), "shape (6, 100, 100, 16)"});
}

TEST(ForecastIO, MissingMemberBadDtypeAndLabels) {
  TempDir dir;
  const auto path = dir.path() / "s" / "t" / "forecast.npz";
  NpyArray sem = make_u8_array({6, 200, 200, 16}, std::vector<uint8_t>(6 * 640000, 17));
  write_npz(path, {{"semantics", sem}});
  expect_error([&] { read_forecast(dir.path(), "s", "t"); }, {path.string(), "ego_traj"});
  NpyArray traj;
  traj.descr = "<i4";
  traj.shape = {6, 2};
  traj.data.assign(48, 0);
  write_npz(path, {{"semantics", sem}, {"ego_traj", traj}});
  expect_error([&] { read_forecast(dir.path(), "s", "t"); }, {path.string(), "dtype"});
  traj.descr = "<f4";
  sem.data[12345] = 40;
  write_npz(path, {{"semantics", sem}, {"ego_traj", traj}});
  expect_error([&] { read_forecast(dir.path(), "s", "t"); }, {path.string(), "step 0"});
}

TEST(ForecastIO, TruncatedAndMissingFilesNameTheFile) {
  TempDir dir;
  write_forecast(dir.path(), sample_forecast());
  const auto path = forecast_sample_path(dir.path(), "scene-0001", "abc123");
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
  expect_error([&] { read_forecast(dir.path(), "scene-0001", "abc123"); }, {path.string()});
  expect_error([&] { read_forecast(dir.path(), "scene-0001", "nope"); },
               {(dir.path() / "scene-0001" / "nope" / "forecast.npz").string(), "missing"});
}

TEST(ForecastIO, WriteRejectsInconsistentForecasts) {
  TempDir dir;
  Forecast f = sample_forecast();
  f.ego_trajectory.points.pop_back();
  expect_error([&] { write_forecast(dir.path(), f); }, {"5 waypoints", "6 steps"});
  f = sample_forecast();
  f.steps[2].semantics[0] = 99;
  expect_error([&] { write_forecast(dir.path(), f); }, {"forecast.npz"});
  EXPECT_FALSE(std::filesystem::exists(forecast_sample_path(dir.path(), f.scene, f.token)));
}

// Debian's python3-numpy lives beside /usr/bin/python3; a python3 earlier on PATH may lack it.
TEST(ForecastIO, NumpyReadsIt) {
  if (std::system("/usr/bin/python3 -c 'import numpy' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "no python3-numpy";
  TempDir dir;
  write_forecast(dir.path(), sample_forecast());
  const auto path = forecast_sample_path(dir.path(), "scene-0001", "abc123");
  const std::string cmd =
      "/usr/bin/python3 -c \"import numpy as np; f = np.load('" + path.string() +
      "'); s = f['semantics']; t = f['ego_traj']; "
      "assert s.shape == (6, 200, 200, 16) and s.dtype == np.uint8; "
      "assert s[3, 103, 100, 2] == 4 and s[3, 10, 23, 0] == 11 and (s == 17).sum() == 6 * (640000 "
      "- 2); "
      "assert t.shape == (6, 2) and t.dtype == np.float32 and abs(t[5, 0] - 15.0) < 1e-6\"";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

// Without numpy: the zip members and .npy headers checked with Python's standard library only.
TEST(ForecastIO, PythonZipfileSeesNumpyLayout) {
  if (std::system("python3 -c 'import zipfile' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "no python3";
  TempDir dir;
  write_forecast(dir.path(), sample_forecast());
  const auto path = forecast_sample_path(dir.path(), "scene-0001", "abc123");
  const std::string cmd =
      "python3 -c \"import zipfile, ast; z = zipfile.ZipFile('" + path.string() +
      "'); "
      "assert sorted(z.namelist()) == ['ego_traj.npy', 'semantics.npy'], z.namelist(); "
      "d = z.read('semantics.npy'); assert d[:6] == b'\\x93NUMPY'; "
      "n = int.from_bytes(d[8:10], 'little'); h = ast.literal_eval(d[10:10 + n].decode()); "
      "assert h['descr'] == '|u1' and h['shape'] == (6, 200, 200, 16) and not h['fortran_order'], "
      "h; "
      "b = d[10 + n:]; assert len(b) == 6 * 640000 and b[((3 * 200 + 103) * 200 + 100) * 16 + 2] "
      "== 4\"";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

}  // namespace
}  // namespace occ
