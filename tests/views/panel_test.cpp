// views/panel.h: what a truth, forecast and diff panel draws for one sample (grid, truth, paths),
// its scores and diff counts, the legend, and the captions made from them.
#include <gtest/gtest.h>

#include "scenes/error.h"
#include "synthetic_world.h"
#include "views/panel.h"
#include "views/panel_text.h"

namespace occ::views {
namespace {

// A scene of 14 frames; a "forecast" from frame 4 whose step s is the truth of frame 5 + s with
// some voxels changed: kWrong relabelled, kFp free voxels filled, kFn occupied voxels emptied.
struct Fixture {
  Scene scene = occ::testing::synthetic_scene("scene-1");
  std::vector<OccupancyGrid> truth;
  Forecast forecast;
  int wrong = 0, fp = 0, fn = 0;
  Fixture() {
    for (int f = 0; f < int(scene.frames.size()); ++f)
      truth.push_back(occ::testing::synthetic_grid(scene, f));
    for (int s = 0; s < 6; ++s) {
      OccupancyGrid g = truth[size_t(5 + s)];
      if (s == 1) {
        for (size_t i = 0; i < g.semantics.size(); ++i) {
          uint8_t& v = g.semantics[i];
          if (v == kFree && fp < 30)
            v = 4, ++fp;
          else if (v == 16 && fn < 20)
            v = kFree, ++fn;
          else if (v == 13 && wrong < 10)
            v = 14, ++wrong;
        }
      }
      forecast.steps.push_back(std::move(g));
    }
    for (int s = 0; s < 6; ++s) forecast.ego_trajectory.points.emplace_back(1.0 + s, 0.0);
    forecast.ego_trajectory.valid.assign(6, true);
  }
  PanelSample sample(int step) const {
    PanelSample p;
    p.scene = &scene;
    p.anchor = 4;
    p.step = step;
    p.shown = step < 0 ? 4 : 4 + step + 1;
    p.truth = &truth[size_t(p.shown)];
    p.forecast = &forecast;
    p.where = "fc/scene-1/f4/forecast.npz";
    return p;
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

TEST(Panel, TruthPanelDrawsTheTruthWithASolidTruePath) {
  const Fixture& f = fixture();
  RenderScene base;
  base.palette = Palette::NuScenes;
  const PanelView v = make_panel(PanelKind::Truth, f.sample(1), base, PanelStyle{});
  EXPECT_EQ(v.scene.grid.semantics, f.truth[6].semantics);
  EXPECT_FALSE(v.scene.truth);
  EXPECT_EQ(v.scene.palette, Palette::NuScenes) << "keeps the base scene";
  EXPECT_FALSE(v.scores);
  ASSERT_EQ(v.scene.trajectories.size(), 1u);
  EXPECT_EQ(v.scene.trajectories[0].style, TrajectoryStyle::Solid);
  EXPECT_EQ(v.scene.trajectories[0].color.g, kTruthPathColor.g);
}

TEST(Panel, ForecastPanelDrawsTheStepScoredWithBothPaths) {
  const Fixture& f = fixture();
  const PanelView v = make_panel(PanelKind::Forecast, f.sample(1), RenderScene{}, PanelStyle{});
  EXPECT_EQ(v.scene.grid.semantics, f.forecast.steps[1].semantics);
  EXPECT_FALSE(v.scene.truth);
  ASSERT_TRUE(v.scores);
  EXPECT_LT(v.scores->miou, 1.0);
  EXPECT_GT(v.scores->miou, 0.5);
  ASSERT_EQ(v.scene.trajectories.size(), 2u);
  EXPECT_EQ(v.scene.trajectories[0].style, TrajectoryStyle::Dashed) << "the truth, as reference";
  EXPECT_EQ(v.scene.trajectories[1].color.r, kPredictedPathColor.r);
  // Step 1 shows frame 6: the predicted path from waypoint 2 on, moved into frame 6.
  EXPECT_EQ(v.scene.trajectories[1].points.size(), 4u);
  const PanelView exact = make_panel(PanelKind::Forecast, f.sample(0), RenderScene{}, PanelStyle{});
  EXPECT_DOUBLE_EQ(exact.scores->miou, 1.0) << "step 0 equals its truth";
  EXPECT_EQ(video_step_caption(PanelKind::Forecast, exact), "mIoU 100.0  IoU 100.0");
}

TEST(Panel, DiffPanelCountsEachKindOfError) {
  const Fixture& f = fixture();
  PanelStyle style;
  style.paths_on_diff = false;
  const PanelView v = make_panel(PanelKind::Diff, f.sample(1), RenderScene{}, style);
  ASSERT_TRUE(v.scene.truth);
  EXPECT_EQ(v.scene.truth->semantics, f.truth[6].semantics);
  EXPECT_EQ(v.scene.grid.semantics, f.forecast.steps[1].semantics);
  EXPECT_EQ(v.diff.false_positive, uint64_t(f.fp));
  EXPECT_EQ(v.diff.false_negative, uint64_t(f.fn));
  EXPECT_EQ(v.diff.wrong, uint64_t(f.wrong));
  EXPECT_TRUE(v.scene.trajectories.empty()) << "paths_on_diff off";
  EXPECT_EQ(video_step_caption(PanelKind::Diff, v), "wrong 10  FP 30  FN 20");
  EXPECT_EQ(figure_caption(PanelKind::Diff, v, std::nullopt),
            "mIoU " + fixed(100.0 * v.scores->miou, 1) + " · 60 wrong");
}

TEST(Panel, ObservedFramesShowTheTruthAndThePredictionStartsAtTheAnchor) {
  const Fixture& f = fixture();
  const PanelView at_anchor =
      make_panel(PanelKind::Forecast, f.sample(-1), RenderScene{}, PanelStyle{});
  EXPECT_EQ(at_anchor.scene.grid.semantics, f.truth[4].semantics);
  EXPECT_FALSE(at_anchor.scores);
  ASSERT_EQ(at_anchor.scene.trajectories.size(), 2u);
  EXPECT_EQ(at_anchor.scene.trajectories[1].points.size(), 6u);
  PanelSample before = f.sample(-1);
  before.shown = 3;
  before.truth = &f.truth[3];
  const PanelView diff = make_panel(PanelKind::Diff, before, RenderScene{}, PanelStyle{});
  ASSERT_TRUE(diff.scene.truth);
  EXPECT_EQ(diff.scene.truth->semantics, diff.scene.grid.semantics) << "nothing wrong yet";
  EXPECT_EQ(diff.scene.trajectories.size(), 1u) << "no prediction before the anchor";
}

TEST(Panel, FigureStyleTakesTheTruePathFromTheAnchor) {
  const Fixture& f = fixture();
  PanelStyle style;
  style.truth_source = TruthPathSource::Anchor;
  const PanelView v = make_panel(PanelKind::Truth, f.sample(2), RenderScene{}, style);
  ASSERT_EQ(v.scene.trajectories.size(), 1u);
  // Step 2 shows frame 7 = anchor + 3: the anchor's waypoints 3..5 remain.
  EXPECT_EQ(v.scene.trajectories[0].points.size(), 3u);
  PanelStyle none;
  none.paths = false;
  EXPECT_TRUE(
      make_panel(PanelKind::Forecast, f.sample(2), RenderScene{}, none).scene.trajectories.empty());
}

TEST(Panel, AForecastOnAnotherGridNamesItsFile) {
  Fixture f = fixture();
  f.forecast.steps[0] = OccupancyGrid::empty(GridSpec{100, 100, 8});
  PanelSample s = f.sample(0);
  s.forecast = &f.forecast;
  try {
    make_panel(PanelKind::Forecast, s, RenderScene{}, PanelStyle{});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fc/scene-1/f4/forecast.npz: forecast grid differs"),
              std::string::npos)
        << e.what();
  }
}

TEST(Panel, LegendHasClassesDiffColoursAndPaths) {
  const Fixture& f = fixture();
  LegendRequest rq;
  rq.histograms = {f.truth[0].histogram()};
  const size_t classes = panel_legend(rq).size();
  EXPECT_GT(classes, 3u);
  rq.diff = true;
  rq.truth_path_label = "true ego path";
  rq.predicted_path_label = "predicted";
  const std::vector<LegendItem> all = panel_legend(rq);
  ASSERT_EQ(all.size(), classes + 5);
  EXPECT_EQ(all[classes].label, "wrong class");
  EXPECT_EQ(all[classes + 3].label, "true ego path");
  EXPECT_TRUE(all[classes + 3].line);
  EXPECT_EQ(all[classes + 4].label, "predicted");
}

TEST(PanelText, NumberFormats) {
  EXPECT_EQ(compact_count(950), "950");
  EXPECT_EQ(compact_count(1234), "1.2k");
  EXPECT_EQ(compact_count(12345), "12k");
  EXPECT_EQ(signed_seconds(1.5), "+1.5 s");
  EXPECT_EQ(signed_seconds(-0.5), "-0.5 s");
  EXPECT_EQ(signed_seconds(0.01), "0.0 s");
  Trajectory t;
  t.points = {{3, 4}, {6, 8}};
  t.valid = {true, false};
  EXPECT_DOUBLE_EQ(*waypoint_distance(t, 0), 5.0);
  EXPECT_FALSE(waypoint_distance(t, 1));
  EXPECT_FALSE(waypoint_distance(t, 2));
}

}  // namespace
}  // namespace occ::views
