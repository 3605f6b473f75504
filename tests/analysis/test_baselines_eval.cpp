// Baselines and whole-set evaluation on a hand-built moving world written to disk: copy decays
// with the horizon, warp beats copy, a perfect forecast scores 100 %, reports are complete, and
// bad forecast folders are reported by file.
#include <cmath>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "analysis/baseline_runner.h"
#include "analysis/baselines.h"
#include "analysis/evaluate.h"
#include "analysis/report.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "synthetic_world.h"

namespace occ {
namespace {

using testing::TempDir;

// CTest runs every test in its own process, so the world (2 scenes x 14 frames) and the
// baseline forecasts are written once into the build tree and shared; a process that loses the
// race to create them discards its copy. Scratch output goes to a per-process temporary folder.
// Bump the version when synthetic_world.cpp changes.
std::filesystem::path shared_root() {
  return std::filesystem::path(OCC_BINARY_DIR) / "test-data" / "analysis-world-v2";
}

Dataset shared_dataset() {
  namespace fs = std::filesystem;
  const fs::path data = shared_root() / "data";
  if (!fs::exists(data / kDatasetInfoFile)) {
    const fs::path tmp = shared_root() / ("data.tmp-" + std::to_string(::getpid()));
    fs::remove_all(tmp);
    testing::write_synthetic_dataset(tmp, 2);
    std::error_code ec;
    fs::rename(tmp, data, ec);  // fails when another process was first: theirs is identical
    if (ec) fs::remove_all(tmp);
  }
  return read_dataset(data);
}

class BaselinesEval : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    dataset_ = new Dataset(shared_dataset());
  }
  static void TearDownTestSuite() {
    delete dataset_;
    delete dir_;
  }
  static std::filesystem::path root() { return dir_->path(); }
  static const Dataset& dataset() { return *dataset_; }

  // Baseline forecasts live in the shared folder (their manifest is written last, so a folder
  // with one is complete); `name` encodes the options.
  static std::filesystem::path baseline(const BaselineOptions& o, const std::string& name) {
    const auto out = shared_root() / name;
    if (!std::filesystem::exists(out / kForecastManifestFile))
      run_baseline(dataset(), "val", out, o);
    return out;
  }
  static ForecastEvaluation run_and_eval(const BaselineOptions& o, const std::string& name,
                                         MetricConvention c = MetricConvention::OccWorld) {
    EvalOptions e;
    e.convention = c;
    return evaluate_forecasts(dataset(), baseline(o, name), e);
  }

  static TempDir* dir_;
  static Dataset* dataset_;
};
TempDir* BaselinesEval::dir_ = nullptr;
Dataset* BaselinesEval::dataset_ = nullptr;

TEST_F(BaselinesEval, CopyScoresHigherAtHalfASecondThanAtThreeSeconds) {
  BaselineOptions o;
  o.method = BaselineMethod::Copy;
  for (MetricConvention c : {MetricConvention::OccWorld, MetricConvention::Occ3D}) {
    const ForecastEvaluation r = run_and_eval(o, "copy", c);
    EXPECT_EQ(r.samples, 8u);  // 2 scenes x frames 4..7
    EXPECT_GT(r.occupancy.scores(0).miou, r.occupancy.scores(5).miou);
    EXPECT_GT(r.occupancy.scores(0).iou, r.occupancy.scores(5).iou + 0.05);
    EXPECT_LT(r.occupancy.scores(5).iou, 0.9);
    // The ego drives at constant velocity, so the constant-velocity planner is exact.
    EXPECT_NEAR(r.planning.l2(3, PlanningConvention::AtTime), 0.0, 1e-5);
    EXPECT_DOUBLE_EQ(
        r.planning.collision(3, PlanningConvention::AtTime, ObstacleSet::VehiclesAndPedestrians),
        0.0);
  }
}

TEST_F(BaselinesEval, WarpBeatsCopyAtThreeSeconds) {
  BaselineOptions copy;
  BaselineOptions warp;
  warp.method = BaselineMethod::Warp;
  warp.ego_motion = EgoMotionSource::GroundTruth;
  warp.agents = AgentMotion::ConstantVelocity;
  const ForecastEvaluation c = run_and_eval(copy, "copy");
  const ForecastEvaluation w = run_and_eval(warp, "warp-gt");
  EXPECT_GT(w.occupancy.scores(5).iou, c.occupancy.scores(5).iou + 0.1);
  EXPECT_GT(w.occupancy.scores(5).miou, c.occupancy.scores(5).miou);
  // The world is exactly rigid and the moving car exactly constant-velocity; only the unseen
  // strip entering the grid (and voxel rounding) is wrong.
  EXPECT_GT(w.occupancy.scores(5).iou, 0.85);
  // Car class: moving the agents beats leaving them fixed in the world.
  warp.agents = AgentMotion::Static;
  const ForecastEvaluation ws = run_and_eval(warp, "warp-gt-static");
  EXPECT_GT(w.occupancy.scores(5).class_iou[4], ws.occupancy.scores(5).class_iou[4]);
}

TEST_F(BaselinesEval, ConstantVelocityEgoMotionEqualsGroundTruthForConstantSpeed) {
  BaselineOptions o;
  o.method = BaselineMethod::Warp;
  o.ego_motion = EgoMotionSource::ConstantVelocity;
  const Scene& s = dataset().scenes[0];
  const OccupancyGrid g = read_labels_npz(frame_labels_path(dataset().root, s, s.frames[5]));
  const Forecast cv = baseline_forecast(s, 5, g, o);
  o.ego_motion = EgoMotionSource::GroundTruth;
  const Forecast gt = baseline_forecast(s, 5, g, o);
  for (int t = 0; t < 6; ++t)
    EXPECT_EQ(cv.steps[size_t(t)].semantics, gt.steps[size_t(t)].semantics);
}

TEST_F(BaselinesEval, PerfectForecastScores100AndL2Zero) {
  const auto out = root() / "perfect";
  for (const SampleRef& s : split_samples(dataset(), "val", {})) {
    Forecast f;
    f.scene = s.scene->name;
    f.token = s.current().token;
    for (int t = 0; t < 6; ++t)
      f.steps.push_back(read_labels_npz(
          frame_labels_path(dataset().root, *s.scene, s.scene->frames[size_t(s.frame + t + 1)])));
    f.ego_trajectory = s.current().ego_future;
    write_forecast(out, f);
  }
  ForecastManifest m;
  m.method = "oracle";
  write_forecast_manifest(out, m);
  for (MetricConvention c : {MetricConvention::OccWorld, MetricConvention::Occ3D}) {
    EvalOptions e;
    e.convention = c;
    const ForecastEvaluation r = evaluate_forecasts(dataset(), out, e);
    for (int t = 0; t < 6; ++t) {
      EXPECT_DOUBLE_EQ(r.occupancy.scores(t).miou, 1.0);
      EXPECT_DOUBLE_EQ(r.occupancy.scores(t).iou, 1.0);
      EXPECT_DOUBLE_EQ(r.planning.l2_step(t), 0.0);
    }
  }
}

TEST_F(BaselinesEval, ResultsDoNotDependOnThreadCount) {
  BaselineOptions o;
  run_and_eval(o, "copy");
  EvalOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = evaluate_forecasts(dataset(), shared_root() / "copy", one);
  const auto b = evaluate_forecasts(dataset(), shared_root() / "copy", two);
  for (int t = 0; t < 6; ++t) {
    EXPECT_EQ(a.occupancy.confusion(t).counts, b.occupancy.confusion(t).counts);
    EXPECT_DOUBLE_EQ(a.planning.l2_step(t), b.planning.l2_step(t));
  }
}

TEST_F(BaselinesEval, MissingOrBrokenForecastNamesTheFile) {
  BaselineOptions o;
  run_and_eval(o, "copy");
  const auto broken = root() / "broken";
  std::filesystem::copy(shared_root() / "copy", broken, std::filesystem::copy_options::recursive);
  const Scene& s = dataset().scenes[1];
  const auto victim = forecast_sample_path(broken, s.name, s.frames[6].token);
  std::filesystem::remove(victim);
  try {
    evaluate_forecasts(dataset(), broken, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(victim.string()), std::string::npos) << e.what();
  }
  std::ofstream(victim) << "not a zip";
  EXPECT_THROW(evaluate_forecasts(dataset(), broken, {}), Error);
  EXPECT_THROW(evaluate_forecasts(dataset(), root() / "nowhere", {}), Error);
}

TEST_F(BaselinesEval, MissingGroundTruthFrameNamesTheFile) {
  BaselineOptions o;
  run_and_eval(o, "copy");
  // A copy of the dataset with one future frame's labels gone after the dataset was read.
  const auto data2 = root() / "data-missing";
  std::filesystem::copy(dataset().root, data2, std::filesystem::copy_options::recursive);
  Dataset d = read_dataset(data2);
  const Scene& s = d.scenes[0];
  const auto victim = frame_labels_path(data2, s, s.frames[9]);
  std::filesystem::remove(victim);
  try {
    evaluate_forecasts(d, shared_root() / "copy", {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(victim.string()), std::string::npos) << e.what();
  }
}

TEST_F(BaselinesEval, SamplesWithoutGroundTruthTrajectorySkipPlanningOnly) {
  BaselineOptions o;
  const auto dir = baseline(o, "copy");
  Dataset d = dataset();  // same files, scene 0 without ego futures (Occ3D without VAD infos)
  for (Frame& f : d.scenes[0].frames) f.ego_future = Trajectory{};
  const ForecastEvaluation r = evaluate_forecasts(d, dir, {});
  EXPECT_EQ(r.samples, 8u);
  EXPECT_EQ(r.samples_without_trajectory, 4u);
  EXPECT_TRUE(r.has_planning);
  EXPECT_EQ(r.planning.samples(0), 4u);
  EXPECT_EQ(r.occupancy.frames(0), 8u);
  for (Frame& f : d.scenes[1].frames) f.ego_future = Trajectory{};
  EXPECT_FALSE(evaluate_forecasts(d, dir, {}).has_planning);
}

TEST_F(BaselinesEval, ReportsNameTheConventionAndFollowThePaperLayout) {
  BaselineOptions o;
  EvalReport rep;
  rep.method = "copy";
  rep.convention = MetricConvention::Occ3D;
  rep.forecast = run_and_eval(o, "copy", MetricConvention::Occ3D);
  rep.forecast_dir = (shared_root() / "copy").string();
  const auto paths = write_reports(rep, root() / "reports", "eval");
  ASSERT_EQ(paths.size(), 4u);
  for (const auto& p : paths) EXPECT_TRUE(std::filesystem::exists(p)) << p;
  const auto j = nlohmann::json::parse(read_file(root() / "reports" / "eval.json"));
  EXPECT_EQ(j["convention"]["occupancy"], "occ3d");
  EXPECT_NEAR(j["forecast"]["miou"]["1s"].get<double>(),
              100 * rep.forecast->occupancy.scores(1).miou, 1e-9);
  const double avg =
      (100 * rep.forecast->occupancy.scores(1).iou + 100 * rep.forecast->occupancy.scores(3).iou +
       100 * rep.forecast->occupancy.scores(5).iou) /
      3;
  EXPECT_NEAR(j["forecast"]["iou"]["avg"].get<double>(), avg, 1e-9);
  EXPECT_EQ(j["forecast"]["steps"].size(), 6u);
  const std::string tex = read_file(root() / "reports" / "eval.tex");
  EXPECT_NE(tex.find("\\begin{tabular}{l|c|ccccc|ccccc}"), std::string::npos);
  EXPECT_NE(tex.find("\\begin{tabular}{l|cc|cccc|cccc}"), std::string::npos);
  EXPECT_NE(tex.find("Occ3D convention"), std::string::npos);
  const std::string md = read_file(root() / "reports" / "eval.md");
  EXPECT_NE(md.find("mask_camera"), std::string::npos);
  const std::string csv = read_file(root() / "reports" / "eval.csv");
  EXPECT_NE(csv.find("copy,occ3d,uniad,forecasting,miou,1s"), std::string::npos);
  EXPECT_NE(report_text(rep).find("Occ3D convention"), std::string::npos);
}

TEST_F(BaselinesEval, ReconstructionMode) {
  const auto recon = root() / "recon";
  const Scene& s = dataset().scenes[0];
  for (int f = 0; f < 3; ++f) {
    OccupancyGrid g = read_labels_npz(frame_labels_path(dataset().root, s, s.frames[size_t(f)]));
    write_labels_npz(reconstruction_path(recon, s.name, s.frames[size_t(f)].token), g);
  }
  const ReconstructionEvaluation r = evaluate_reconstruction(dataset(), recon, {});
  EXPECT_EQ(r.frames, 3u);
  EXPECT_EQ(r.missing, 2 * 14u - 3u);
  EXPECT_DOUBLE_EQ(r.occupancy.scores(0).miou, 1.0);
  EXPECT_THROW(evaluate_reconstruction(dataset(), shared_root() / "copy", {}),
               Error);  // no labels.npz there
}

TEST(Warp, IdentityAndWholeVoxelShift) {
  OccupancyGrid g = OccupancyGrid::empty();
  g.at(50, 60, 3) = 15;
  Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_EQ(warp_grid(g, I, {}, 0.5, AgentMotion::Static).semantics, g.semantics);
  // The ego moved 0.8 m forward: the world appears 2 voxels further back.
  Eigen::Isometry3d T = I;
  T.translation() = Eigen::Vector3d(0.8, 0, 0);
  const OccupancyGrid w = warp_grid(g, T, {}, 0.5, AgentMotion::Static);
  EXPECT_EQ(w.at(48, 60, 3), 15);
  EXPECT_EQ(w.occupied_count(), 1u);
  // An agent moving 2 m/s forward for 0.5 s (one voxel... 1 m = 2.5 voxels) while the ego stands.
  OccupancyGrid c = OccupancyGrid::empty();
  c.at(120, 100, 2) = 4;
  AgentBox a;
  a.center_ego = c.spec.voxel_center(120, 100, 2).cast<double>();
  a.size = Eigen::Vector3d(0.4, 0.4, 0.4);
  a.velocity_ego = Eigen::Vector2d(1.6, 0);  // 0.8 m in 0.5 s = 2 voxels
  const OccupancyGrid m = warp_grid(c, I, {a}, 0.5, AgentMotion::ConstantVelocity);
  EXPECT_EQ(m.at(122, 100, 2), 4);
  EXPECT_EQ(m.at(120, 100, 2), kFree);
  EXPECT_EQ(m.occupied_count(), 1u);
}

}  // namespace
}  // namespace occ
