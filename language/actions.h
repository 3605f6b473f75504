// The action vocabulary (the paper's section 3.2, FACTS.md section 2): each coordinate of the
// ego's per-step displacement is mapped to the nearest of N bins fitted "on the statistics of the
// trajectory set". Frame: the ego frame of the current sample (x forward, y left, metres), the
// frame Frame::ego_future uses. A waypoint becomes two action tokens, x then y: local ids
// [0, N) are x bins, [N, 2N) y bins (Vocabulary::action_id maps them into the unified id space).
//
// Encoding uses error feedback: the bin for step t is the one nearest to (true waypoint t -
// decoded waypoint t-1), so quantisation errors do not pile up along the trajectory and every
// decoded waypoint lies within half a bin of the true one (for in-range values).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scenes/scene.h"

namespace occ::language {

// N, per axis. 256 keeps the round-trip error on generated datasets well under the 0.05 m mean
// at 3 s (docs/LANGUAGE.md has the measured figures).
constexpr int kDefaultActionBins = 256;

struct ActionBins {
  std::vector<double> x, y;  // bin centres per axis, strictly increasing, same count N
  // The range each axis was fitted on: values outside are clamped to the end bins (and counted).
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  // Provenance, informational: what the bins were fitted on.
  std::string dataset, split;
  size_t samples = 0;  // per-step displacements used

  int bins_per_axis() const { return int(x.size()); }
  int token_count() const { return 2 * int(x.size()); }
  // Hex digest of the centres and ranges: two files with the same fingerprint decode alike.
  std::string fingerprint() const;
};

struct EncodedActions {
  std::vector<int> tokens;  // 2 per waypoint: x bin, then N + y bin
  int clamped = 0;          // coordinates that fell outside the fitted range
};

// Per-step displacements (dx, dy) of the ego futures of a split's frames, ego frame of each
// sample; steps past the end of a scene (Trajectory::valid false) are left out. Throws
// occ::Error naming `where` for a NaN/inf waypoint or when the split yields no displacement.
std::vector<Eigen::Vector2d> ego_step_offsets(const Dataset& dataset, const std::string& split,
                                              const std::string& where);

// Per-axis 1-D k-means (Lloyd's algorithm, quantile start) with `bins` centres per axis:
// the mean-squared-error optimal quantiser for nearest-bin mapping. Deterministic.
// Throws occ::Error naming `where` for bins < 2, no samples or a non-finite sample.
ActionBins fit_action_bins(const std::vector<Eigen::Vector2d>& offsets, int bins,
                           const std::string& where);

// Cumulative waypoints (ego frame, as Trajectory::points) -> tokens. NaN/inf is an occ::Error
// naming `where`; out-of-range coordinates clamp and are counted.
EncodedActions encode_waypoints(const ActionBins& bins,
                                const std::vector<Eigen::Vector2d>& waypoints,
                                const std::string& where = "actions");
// Tokens (pairs x, y) -> cumulative waypoints. An odd count, an x token in a y slot or an id
// outside [0, 2N) is an occ::Error naming `where`.
std::vector<Eigen::Vector2d> decode_waypoints(const ActionBins& bins,
                                              const std::vector<int>& tokens,
                                              const std::string& where = "actions");
// Trajectory conveniences (the ego frame): encode its valid prefix; decode to a full trajectory.
EncodedActions encode_trajectory(const ActionBins& bins, const Trajectory& trajectory,
                                 const std::string& where = "actions");
Trajectory decode_trajectory(const ActionBins& bins, const std::vector<int>& tokens,
                             const std::string& where = "actions");

// Round trip (encode -> decode) error of a split's ego futures, L2 metres between true and
// decoded cumulative waypoints at 1, 2 and 3 s (steps 2, 4, 6), over the frames valid there.
struct ActionRoundTrip {
  std::array<double, 3> mean{}, max{};
  std::array<size_t, 3> count{};
  size_t trajectories = 0;
  size_t clamped = 0;  // coordinates clamped
};
ActionRoundTrip measure_round_trip(const ActionBins& bins, const Dataset& dataset,
                                   const std::string& split, const std::string& where);

// actions.json (schema in docs/LANGUAGE.md); written atomically, read with full validation
// (errors name the file).
void write_action_bins(const std::filesystem::path& path, const ActionBins& bins);
ActionBins read_action_bins(const std::filesystem::path& path);
// Validates centres and ranges (sorted, finite, equal counts); throws occ::Error naming `where`.
void check_action_bins(const ActionBins& bins, const std::string& where);

}  // namespace occ::language
