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

// Speeds (m/s) of the status rule: above kMovingSpeed a box is moving (mmdet3d's threshold when
// it turns nuScenes velocities into attributes); a track is "one that moves" when it is faster
// than kTrackMovesSpeed in some frame of the scene (well above the jitter of estimated
// velocities of parked cars).
constexpr double kMovingSpeed = 0.2;
constexpr double kTrackMovesSpeed = 1.0;

// Gives a status to the agents of the frames flagged in `derive` (infos without attributes) from
// class and velocity, by the rule of docs/DATA.md, and marks each with status_derived. Boxes of
// classes without nuScenes attributes (traffic cone, barrier) and boxes whose velocity is unknown
// keep no status.
void derive_statuses(Scene& scene, const std::vector<bool>& derive);

}  // namespace occ::info_json
