// The token-shift forecast, a baseline between copy/warp and the world model: the last observed
// scene's token grid is moved by the constant-velocity ego motion on the token grid itself
// (nearest token under each cell's centre, one 3.2 m cell of the default tokenizer at a time) and
// decoded by the tokenizer. A world model that has learned no more than the ego's motion lands
// near it; OccLLaMA has to beat it.
#pragma once

#include <Eigen/Geometry>

#include "analysis/forecast_io.h"
#include "model/tokenizer.h"
#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ::model {

// The token grid seen from a future ego pose, `current_from_future` (that pose in the current
// ego frame): each cell of the result takes the token under its centre in `current`, by
// backward mapping in the BEV plane (rotations leave no holes). Cells whose source falls off the
// grid repeat the nearest edge token: beyond the edge lies more of the same road and ground more
// often than anything else, and the tokenizer has no "unknown" code. `grid` is the voxel layout
// the tokens cover (one token = grid.nx / current.height voxels a side).
TokenGrid shift_tokens(const TokenGrid& current, const Eigen::Isometry3d& current_from_future,
                       const GridSpec& grid);

// The forecast of sample (scene, frame) from its last observed occupancy: encode, shift to each
// of `horizon` constant-velocity future poses, decode in one batch; trajectory from the
// constant-velocity planner.
Forecast token_shift_forecast(const SceneTokenizer& tokenizer, const Scene& scene, int frame,
                              const OccupancyGrid& last_observed, int horizon = kFutureSteps);

}  // namespace occ::model
