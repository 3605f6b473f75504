#include "views/path_overlay.h"

namespace occ::views {

std::optional<TrajectoryOverlay> path_overlay(const Trajectory& path, int first, PathRole role,
                                              const PathLook& look,
                                              const Eigen::Isometry3d* to_shown) {
  auto valid = [&](size_t i) { return i >= path.valid.size() || path.valid[i]; };
  auto move = [&](const Eigen::Vector2d& p) {
    if (to_shown == nullptr) return Eigen::Vector2f(float(p.x()), float(p.y()));
    const Eigen::Vector3d q = *to_shown * Eigen::Vector3d(p.x(), p.y(), 0);
    return Eigen::Vector2f(float(q.x()), float(q.y()));
  };
  if (first < 0) first = 0;
  TrajectoryOverlay o;
  for (size_t i = size_t(first); i < path.points.size(); ++i)
    if (valid(i)) o.points.push_back(move(path.points[i]));
  if (o.points.empty()) return std::nullopt;
  // Where the ego is at step `first`: the last valid waypoint before it, or the origin.
  o.start = move(Eigen::Vector2d::Zero());
  for (int i = std::min(first, int(path.points.size())) - 1; i >= 0; --i)
    if (valid(size_t(i))) {
      o.start = move(path.points[size_t(i)]);
      break;
    }
  o.color = role == PathRole::Truth ? kTruthPathColor : kPredictedPathColor;
  o.style = look.style;
  o.radius = look.radius;
  o.label = role == PathRole::Truth ? "ground truth" : "predicted";
  return o;
}

Eigen::Isometry3d ego_frame_change(const Scene& scene, int from, int to) {
  return scene.frames.at(size_t(to)).ego_to_global.inverse() *
         scene.frames.at(size_t(from)).ego_to_global;
}

std::optional<TrajectoryOverlay> truth_path(const Scene& scene, int source, int shown, int first,
                                            const PathLook& look) {
  const Trajectory& path = scene.frames.at(size_t(source)).ego_future;
  if (source == shown) return path_overlay(path, first, PathRole::Truth, look);
  const Eigen::Isometry3d to_shown = ego_frame_change(scene, source, shown);
  return path_overlay(path, first, PathRole::Truth, look, &to_shown);
}

std::optional<TrajectoryOverlay> predicted_path(const Scene& scene, const Trajectory& predicted,
                                                int anchor, int shown, int first,
                                                const PathLook& look) {
  const Eigen::Isometry3d to_shown = ego_frame_change(scene, anchor, shown);
  return path_overlay(predicted, first, PathRole::Predicted, look, &to_shown);
}

}  // namespace occ::views
