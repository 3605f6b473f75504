// The ego-path overlays every view draws (occ render, occ figure, occ video, the studio): the true
// path in one colour and the predicted path in another, everywhere; invalid waypoints (past the
// end of a scene) are skipped, never cut the path short.
#pragma once

#include <optional>

#include <Eigen/Geometry>

#include "render/render_scene.h"
#include "scenes/scene.h"

namespace occ::views {

// The same in every output, so figures, videos and single renders read alike.
inline constexpr Rgb kTruthPathColor{40, 220, 90};
inline constexpr Rgb kPredictedPathColor{255, 196, 0};

enum class PathRole { Truth, Predicted };

// How a path is drawn where it is shown (a reference path beside a prediction is dashed).
struct PathLook {
  TrajectoryStyle style = TrajectoryStyle::Solid;
  float radius = 0.18f;  // tube radius, metres
};

// The waypoints of `path` from index `first` on (waypoint t is at (t + 1) x 0.5 s), skipping the
// invalid ones, starting where the ego is at step `first` (the origin for 0, else the last valid
// waypoint before `first`). `to_shown`, when given, moves them from the path's ego frame into the
// ego frame of the frame shown. nullopt when no valid waypoint is left.
std::optional<TrajectoryOverlay> path_overlay(const Trajectory& path, int first, PathRole role,
                                              const PathLook& look,
                                              const Eigen::Isometry3d* to_shown = nullptr);

// Moves points from frame `from`'s ego frame into frame `to`'s (both indices into scene.frames).
Eigen::Isometry3d ego_frame_change(const Scene& scene, int from, int to);

// The true ego path of frame `source` (its ego_future) from step `first` on, seen from frame
// `shown` (untransformed when source == shown).
std::optional<TrajectoryOverlay> truth_path(const Scene& scene, int source, int shown, int first,
                                            const PathLook& look);

// A forecast's predicted path (in the ego frame of its anchor, the last observed frame) from step
// `first` on, seen from frame `shown`.
std::optional<TrajectoryOverlay> predicted_path(const Scene& scene, const Trajectory& predicted,
                                                int anchor, int shown, int first,
                                                const PathLook& look);

}  // namespace occ::views
