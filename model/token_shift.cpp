#include "model/token_shift.h"

#include <algorithm>
#include <cmath>

#include "analysis/baselines.h"
#include "scenes/error.h"

namespace occ::model {

TokenGrid shift_tokens(const TokenGrid& current, const Eigen::Isometry3d& current_from_future,
                       const GridSpec& grid) {
  if (current.height <= 0 || current.width <= 0 ||
      current.codes.size() != size_t(current.height) * size_t(current.width))
    throw Error("shift_tokens", "the token grid's codes do not match its size");
  if (grid.nx % current.height != 0 || grid.ny % current.width != 0)
    throw Error("shift_tokens", "a " + std::to_string(current.height) + " x " +
                                    std::to_string(current.width) + " token grid does not tile a " +
                                    std::to_string(grid.nx) + " x " + std::to_string(grid.ny) +
                                    " voxel grid");
  const double cell_x = grid.voxel_size * double(grid.nx / current.height);
  const double cell_y = grid.voxel_size * double(grid.ny / current.width);
  const Eigen::Matrix2d R = current_from_future.rotation().topLeftCorner<2, 2>();
  const Eigen::Vector2d t = current_from_future.translation().head<2>();
  const Eigen::Vector2d origin = grid.origin.head<2>().cast<double>();
  TokenGrid out;
  out.height = current.height;
  out.width = current.width;
  out.codes.resize(current.codes.size());
  for (int i = 0; i < out.height; ++i)
    for (int j = 0; j < out.width; ++j) {
      const Eigen::Vector2d centre =
          origin + Eigen::Vector2d((i + 0.5) * cell_x, (j + 0.5) * cell_y);
      const Eigen::Vector2d p = R * centre + t - origin;  // in the current frame, from the corner
      const int si = std::clamp(int(std::floor(p.x() / cell_x)), 0, current.height - 1);
      const int sj = std::clamp(int(std::floor(p.y() / cell_y)), 0, current.width - 1);
      out.codes[size_t(i) * size_t(out.width) + size_t(j)] = current.at(si, sj);
    }
  return out;
}

Forecast token_shift_forecast(const SceneTokenizer& tokenizer, const Scene& scene, int frame,
                              const OccupancyGrid& last_observed, int horizon) {
  Forecast f;
  f.scene = scene.name;
  f.token = scene.frames.at(size_t(frame)).token;
  f.ego_trajectory = constant_velocity_plan(scene, frame, horizon);
  const TokenGrid now = tokenizer.encode(last_observed);
  const std::vector<Eigen::Isometry3d> poses =
      future_ego_poses(scene, frame, horizon, EgoMotionSource::ConstantVelocity);
  std::vector<TokenGrid> shifted;
  for (const Eigen::Isometry3d& pose : poses)
    shifted.push_back(shift_tokens(now, pose, last_observed.spec));
  std::vector<const TokenGrid*> ptrs;
  for (const TokenGrid& g : shifted) ptrs.push_back(&g);
  f.steps = tokenizer.decode(ptrs);
  return f;
}

}  // namespace occ::model
