#include "views/step_planner.h"

#include <algorithm>

#include "scenes/error.h"
#include "scenes/scene.h"  // kFutureSteps

namespace occ::views {
namespace {

bool has_forecast(const StepPlanRequest::Forecaster& f, int frame) {
  return frame >= 0 && frame < int(f.predicted_from.size()) && f.predicted_from[size_t(frame)];
}

}  // namespace

StepPlan plan_steps(const StepPlanRequest& rq) {
  const int n_frames = rq.frames;
  StepPlan plan;
  if (rq.walk == VideoWalk::Rolling) {
    for (int n = 0; n < n_frames; ++n) {
      VideoStep s;
      s.frame = n;
      const int a = n - rq.horizon_steps;
      for (const auto& f : rq.forecasters)
        s.picks.push_back(has_forecast(f, a) ? ForecastPick{a, rq.horizon_steps - 1}
                                             : ForecastPick{});
      plan.steps.push_back(std::move(s));
    }
    return plan;
  }

  // Anchor walk: choose the anchor (the first frame with a forecast, unless given).
  int anchor = rq.anchor;
  if (anchor < 0) {
    if (rq.forecasters.empty()) {
      anchor = std::min(rq.history_steps, n_frames - 1);
    } else {
      for (int a = 0; a < n_frames && anchor < 0; ++a)
        if (has_forecast(rq.forecasters[0], a)) anchor = a;
      if (anchor < 0)
        throw Error(rq.forecasters[0].name,
                    "has no forecast for any frame of scene '" + rq.scene + "'");
    }
  }
  if (anchor >= n_frames)
    throw Error("--anchor", "scene '" + rq.scene + "' has " + std::to_string(n_frames) +
                                " frames; anchor " + std::to_string(anchor) + " is out of range");
  for (const auto& f : rq.forecasters)
    if (!has_forecast(f, anchor))
      throw Error(f.name, "no forecast for anchor frame " + std::to_string(anchor) + " of scene '" +
                              rq.scene +
                              "' (the anchor must be a frame the forecaster predicted from; see "
                              "forecast.json)");
  const int horizon = rq.forecasters.empty() ? kFutureSteps : rq.forecasters[0].horizon;
  for (int r = -rq.history_steps; r <= horizon; ++r) {
    const int n = anchor + r;
    if (n < 0 || n >= n_frames) continue;
    VideoStep s;
    s.frame = n;
    s.relative = r;
    s.phase = r < 0 ? VideoPhase::History : r == 0 ? VideoPhase::Now : VideoPhase::Future;
    for (const auto& f : rq.forecasters)
      // At the anchor itself (step -1) the forecast is read for its predicted path only.
      s.picks.push_back(r > 0 && r <= f.horizon ? ForecastPick{anchor, r - 1}
                        : r == 0                ? ForecastPick{anchor, -1}
                                                : ForecastPick{});
    plan.steps.push_back(std::move(s));
  }
  plan.anchor = anchor;
  return plan;
}

}  // namespace occ::views
