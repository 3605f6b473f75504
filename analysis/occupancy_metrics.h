// Semantic occupancy metrics exactly as the field reports them (FACTS.md section 3): per future
// step, a confusion matrix over classes 0..17 is accumulated over the WHOLE evaluation set; then
//   IoU_c = correct_c / (seen_c + positive_c - correct_c)   seen = #gt==c, positive = #pred==c
//   mIoU  = mean of IoU_c over c = 0..16 (17 "free" excluded)
//   IoU   = the same formula for "occupied" (label != 17) vs free.
// Two conventions, and every report says which:
//   OccWorld: every voxel counts (no mask); a class with seen == 0 scores 1.0 (even if predicted).
//   Occ3D:    only voxels with mask_camera == 1 count; a class with seen + positive == 0 is NaN
//             and left out of the mean (numpy nanmean); seen == 0 < positive scores 0.
// The tokenizer's validation (reconstruction: one step, single frames) and the video captions use
// this same accumulator; there is no second copy of this arithmetic in the project.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "scenes/classes.h"
#include "scenes/grid.h"

namespace occ {

enum class MetricConvention { OccWorld, Occ3D };
std::string_view convention_name(MetricConvention c);  // "occworld" / "occ3d"
std::optional<MetricConvention> parse_convention(std::string_view name);
// One line for reports, e.g. "OccWorld convention: no visibility mask, absent class = 1".
std::string convention_description(MetricConvention c);
inline bool uses_camera_mask(MetricConvention c) {
  return c == MetricConvention::Occ3D;
}

// Rows = ground truth, columns = prediction, classes 0..17 (17 = free).
struct ConfusionMatrix {
  std::array<uint64_t, kNumClasses * kNumClasses> counts{};

  uint64_t at(int gt, int pred) const { return counts[size_t(gt) * kNumClasses + size_t(pred)]; }
  uint64_t seen(int c) const;      // row sum: #(gt == c)
  uint64_t positive(int c) const;  // column sum: #(pred == c)
  uint64_t correct(int c) const { return at(c, c); }
  uint64_t total() const;

  // Counts n voxels; where mask != nullptr only voxels with mask[i] != 0. Labels must be 0..17:
  // a larger one throws occ::Error(where, ...) and leaves the matrix unchanged.
  void add(const uint8_t* gt, const uint8_t* pred, const uint8_t* mask, size_t n,
           const std::string& where = "");
  void merge(const ConfusionMatrix& other);
};

// IoU of class c (0..17) from accumulated counts under a convention; NaN where the convention
// says the class does not count (Occ3D, seen + positive == 0).
double class_iou(const ConfusionMatrix& m, int c, MetricConvention conv);
// mIoU over classes 0..16, in [0, 1].
double mean_iou(const ConfusionMatrix& m, MetricConvention conv);
// Occupied (any class != 17) vs free, in [0, 1]; the absent rule applies when no voxel is
// occupied in the ground truth.
double geometry_iou(const ConfusionMatrix& m, MetricConvention conv);

// Scores of one step, as fractions in [0, 1] (reports multiply by 100).
struct StepScores {
  double miou = 0;
  double iou = 0;
  std::array<double, kNumSemanticClasses> class_iou{};  // NaN = not counted (Occ3D)
  uint64_t frames = 0;                                  // grids accumulated at this step
  uint64_t voxels = 0;                                  // voxels counted (after the mask)
};

// The per-step accumulator. Not thread-safe; give each thread its own and merge().
class OccupancyMetrics {
 public:
  explicit OccupancyMetrics(int steps = 6, MetricConvention conv = MetricConvention::OccWorld);
  // Reconstruction mode: one step, single frames (the tokenizer's recon mIoU / IoU).
  static OccupancyMetrics reconstruction(MetricConvention conv = MetricConvention::OccWorld) {
    return OccupancyMetrics(1, conv);
  }

  int steps() const { return int(confusion_.size()); }
  MetricConvention convention() const { return convention_; }

  // Adds the prediction for step `step` (0-based: step 0 = 0.5 s) against its ground truth.
  // Under Occ3D the ground truth's mask_camera is applied; a ground truth without one throws.
  // Grid specs must match; `where` names the sample in errors.
  void add(int step, const OccupancyGrid& pred, const OccupancyGrid& gt,
           const std::string& where = "");
  // Raw form (mask may be nullptr = count all); used by benchmarks and the tokenizer.
  void add(int step, const uint8_t* pred, const uint8_t* gt, const uint8_t* mask, size_t n,
           const std::string& where = "");
  void merge(const OccupancyMetrics& other);

  const ConfusionMatrix& confusion(int step) const;
  uint64_t frames(int step) const;
  StepScores scores(int step) const;

 private:
  MetricConvention convention_;
  std::vector<ConfusionMatrix> confusion_;
  std::vector<uint64_t> frames_;
};

}  // namespace occ
