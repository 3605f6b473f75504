// views/step_planner.h: the frames and forecast steps of both walks, from nothing but the scene's
// length and which frames each forecaster predicted from.
#include <gtest/gtest.h>

#include "scenes/error.h"
#include "views/step_planner.h"

namespace occ::views {
namespace {

// A forecaster that predicted from frames [first, last] of a scene of `frames`.
StepPlanRequest::Forecaster forecaster(const std::string& name, int frames, int first, int last,
                                       int horizon = 6) {
  StepPlanRequest::Forecaster f;
  f.name = name;
  f.horizon = horizon;
  for (int n = 0; n < frames; ++n) f.predicted_from.push_back(n >= first && n <= last);
  return f;
}

StepPlanRequest request(VideoWalk walk, int frames = 20) {
  StepPlanRequest rq;
  rq.scene = "scene-7";
  rq.frames = frames;
  rq.walk = walk;
  return rq;
}

std::string message_of(const StepPlanRequest& rq) {
  try {
    plan_steps(rq);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(StepPlanner, RollingShowsEveryFrameWithTheForecastMadeHorizonEarlier) {
  StepPlanRequest rq = request(VideoWalk::Rolling);
  rq.horizon_steps = 2;
  rq.forecasters = {forecaster("warp", 20, 4, 13), forecaster("copy", 20, 6, 13)};
  const StepPlan plan = plan_steps(rq);
  ASSERT_EQ(plan.steps.size(), 20u);
  EXPECT_EQ(plan.anchor, -1);
  for (int n = 0; n < 20; ++n) {
    const VideoStep& s = plan.steps[size_t(n)];
    EXPECT_EQ(s.frame, n);
    EXPECT_EQ(s.relative, 0);
    EXPECT_EQ(s.phase, VideoPhase::None);
    ASSERT_EQ(s.picks.size(), 2u);
    const int made = n - 2;
    EXPECT_EQ(s.picks[0], (made >= 4 && made <= 13 ? ForecastPick{made, 1} : ForecastPick{})) << n;
    EXPECT_EQ(s.picks[1], (made >= 6 && made <= 13 ? ForecastPick{made, 1} : ForecastPick{})) << n;
  }
}

TEST(StepPlanner, AnchorWalkDefaultsToTheFirstForecastAndWalksHistoryThenFuture) {
  StepPlanRequest rq = request(VideoWalk::Anchor);
  rq.history_steps = 3;
  rq.forecasters = {forecaster("warp", 20, 4, 13)};
  const StepPlan plan = plan_steps(rq);
  EXPECT_EQ(plan.anchor, 4);
  ASSERT_EQ(plan.steps.size(), 3u + 1u + 6u);
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    const VideoStep& s = plan.steps[i];
    const int r = int(i) - 3;
    EXPECT_EQ(s.relative, r);
    EXPECT_EQ(s.frame, 4 + r);
    EXPECT_EQ(s.phase, r < 0 ? VideoPhase::History : r == 0 ? VideoPhase::Now : VideoPhase::Future);
    // Observed frames show no forecast step; the anchor reads the forecast for its path only.
    const ForecastPick expected = r > 0    ? ForecastPick{4, r - 1}
                                  : r == 0 ? ForecastPick{4, -1}
                                           : ForecastPick{};
    EXPECT_EQ(s.picks[0], expected);
  }
}

TEST(StepPlanner, AnchorWalkClipsToTheSceneAndToEachHorizon) {
  StepPlanRequest rq = request(VideoWalk::Anchor, 12);
  rq.anchor = 9;  // only 2 future frames left
  rq.history_steps = 12;
  rq.forecasters = {forecaster("long", 12, 0, 11, 6), forecaster("short", 12, 0, 11, 1)};
  const StepPlan plan = plan_steps(rq);
  ASSERT_EQ(plan.steps.size(), 12u);  // frames 0..11
  EXPECT_EQ(plan.steps.front().frame, 0);
  EXPECT_EQ(plan.steps.front().relative, -9);
  EXPECT_EQ(plan.steps.back().frame, 11);
  EXPECT_EQ(plan.steps.back().picks[0], (ForecastPick{9, 1}));
  EXPECT_EQ(plan.steps.back().picks[1], ForecastPick{}) << "past the short horizon";
  EXPECT_EQ(plan.steps[10].picks[1], (ForecastPick{9, 0}));
}

TEST(StepPlanner, GroundTruthOnlyAnchorsAfterTheHistory) {
  StepPlanRequest rq = request(VideoWalk::Anchor);
  rq.history_steps = 3;
  const StepPlan plan = plan_steps(rq);
  EXPECT_EQ(plan.anchor, 3);
  EXPECT_EQ(plan.steps.size(), 3u + 1u + 6u);
  EXPECT_TRUE(plan.steps[0].picks.empty());
}

TEST(StepPlanner, ErrorsNameTheForecasterOrTheAnchor) {
  StepPlanRequest rq = request(VideoWalk::Anchor);
  rq.forecasters = {forecaster("runs/warp", 20, 4, 13), forecaster("runs/copy", 20, 8, 13)};
  std::string m = message_of(rq);  // anchor 4: copy has nothing from there
  EXPECT_NE(m.find("runs/copy: no forecast for anchor frame 4 of scene 'scene-7'"),
            std::string::npos)
      << m;
  rq.anchor = 20;
  m = message_of(rq);
  EXPECT_NE(m.find("--anchor: scene 'scene-7' has 20 frames; anchor 20 is out of range"),
            std::string::npos)
      << m;
  rq.anchor = -1;
  rq.forecasters = {forecaster("runs/none", 20, 1, 0)};
  m = message_of(rq);
  EXPECT_NE(m.find("runs/none: has no forecast for any frame of scene 'scene-7'"),
            std::string::npos)
      << m;
}

}  // namespace
}  // namespace occ::views
