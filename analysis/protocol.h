// Which samples a forecasting evaluation covers (FACTS.md section 3): a sample is the last
// observed frame of a window of `history_frames` frames (2 s = 5 frames at 2 Hz, the current one
// included) followed by `horizon` future frames (6 = 3 s) of the same scene.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "scenes/scene.h"

namespace occ {

struct ForecastProtocol {
  int history_frames = 5;      // observed frames incl. the current one
  int horizon = kFutureSteps;  // future frames to predict
};

struct SampleRef {
  const Scene* scene = nullptr;
  int frame = 0;  // index of the last observed frame in scene->frames
  const Frame& current() const { return scene->frames[size_t(frame)]; }
  // "scene-0001/<token>", for progress lines and error messages.
  std::string label() const;
};

// The samples of one scene, in time order (none when the scene is shorter than the window).
std::vector<SampleRef> scene_samples(const Scene& scene, const ForecastProtocol& protocol);
// The samples of a split, scenes in split order; throws occ::Error for an unknown split.
std::vector<SampleRef> split_samples(const Dataset& dataset, std::string_view split,
                                     const ForecastProtocol& protocol);

}  // namespace occ
