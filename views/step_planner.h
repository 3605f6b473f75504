// Which frames a video shows and which forecast step each forecast panel shows at each of them:
// a pure function of the scene's length and which frames each forecaster predicted from, so it
// is tested without reading or rendering anything. docs/RENDERING.md ("Videos") describes the
// two walks.
#pragma once

#include <string>
#include <vector>

#include "exports/video_compositor.h"  // VideoPhase

namespace occ::views {

// Rolling: one video frame per scene frame; each forecast panel shows the prediction of that
// frame made `horizon_steps` steps earlier. Anchor: one forecast followed through time: the
// history before the anchor frame, then its future steps.
enum class VideoWalk { Rolling, Anchor };

// Which forecast step a forecast panel shows at one video frame.
struct ForecastPick {
  int anchor = -1;  // scene frame index of the forecast's last observed frame; -1 = none
  int step = -1;    // 0-based step: the grid for frame anchor + step + 1; -1 = observed only
  bool operator==(const ForecastPick& o) const { return anchor == o.anchor && step == o.step; }
};

// One video frame: the scene frame shown and, per forecaster, the forecast step.
struct VideoStep {
  int frame = 0;
  int relative = 0;  // anchor walk: steps from the anchor (-history..horizon); rolling: 0
  VideoPhase phase = VideoPhase::None;
  std::vector<ForecastPick> picks;  // per forecaster
};

struct StepPlanRequest {
  std::string scene;  // for messages
  int frames = 0;     // the scene's length
  VideoWalk walk = VideoWalk::Rolling;
  int horizon_steps = 2;  // rolling: steps ahead
  int anchor = -1;        // anchor walk: the last observed frame; -1 = first with a forecast
  int history_steps = 3;  // anchor walk: observed frames before it
  struct Forecaster {
    std::string name;                  // its folder, for messages
    int horizon = 6;                   // steps it predicts
    std::vector<bool> predicted_from;  // per scene frame: a forecast made there exists
  };
  std::vector<Forecaster> forecasters;
};

struct StepPlan {
  std::vector<VideoStep> steps;
  int anchor = -1;  // anchor walk: the anchor used; rolling: -1
};

// Throws occ::Error when the anchor is out of range or a forecaster has no forecast from it
// (or, choosing the anchor, from any frame).
StepPlan plan_steps(const StepPlanRequest& request);

}  // namespace occ::views
