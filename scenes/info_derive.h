// Internal to occ_scenes (not a public header): what the info reader derives when an info file
// does not state it (docs/DATA.md, "What the reader derives"): the ego speed from the poses, and
// (derive_statuses) an agent status from class and velocity.
#pragma once

#include <vector>

#include "scenes/scene.h"

namespace occ::info_json {

// Sets the ego speed of the frames flagged in `derive`: from ego_to_global of the neighbouring
// frames over their time difference (central difference, one-sided at the scene's ends); in a
// scene of one frame from the first valid ego-future waypoint over 0.5 s; else 0 and Unknown.
// Each frame's ego_speed_source says which.
void derive_ego_speeds(Scene& scene, const std::vector<bool>& derive);

}  // namespace occ::info_json
