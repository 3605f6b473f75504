#include "analysis/occupancy_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "scenes/error.h"

namespace occ {
namespace {

constexpr int K = kNumClasses;
// Histogram bins: 19 x 19 labels (18 = "label > 17", an error) plus one bin for masked voxels.
constexpr int kLabelBins = K + 1;
constexpr int kMaskedBin = kLabelBins * kLabelBins;
constexpr int kBins = kMaskedBin + 1;
// Voxels per block, small enough that uint32 bins never overflow and the four partial
// histograms stay in L1.
constexpr size_t kBlock = size_t(1) << 20;

inline uint32_t clamp_label(uint8_t v) {
  return v > kFree ? uint32_t(K) : uint32_t(v);
}

constexpr uint64_t kFreeWord = 0x1111111111111111ull;  // eight voxels labelled 17
constexpr uint64_t kOnesWord = 0x0101010101010101ull;  // eight mask bytes equal to 1

inline uint64_t load8(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

// Counting works on 8-voxel words (a column half in the Occ3D layout). Most words are free in
// both grids (the upper halves of columns) or identical (correct predictions): those take one
// add or a 1-D histogram; only words where the grids differ need the 2-D (gt, pred) histogram.
// Four interleaved partial histograms keep runs of one bin from serialising on a single counter.
void count_block(const uint8_t* gt, const uint8_t* pred, const uint8_t* mask, size_t n,
                 uint32_t (*hist)[kBins], uint64_t& free_pairs, uint64_t& masked) {
  auto pairs = [&](size_t i, size_t len) {
    for (size_t l = 0; l < len; ++l) {
      const uint32_t bin = clamp_label(gt[i + l]) * kLabelBins + clamp_label(pred[i + l]);
      hist[l & 3][mask && !mask[i + l] ? uint32_t(kMaskedBin) : bin]++;
    }
  };
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    if (mask) {
      const uint64_t m = load8(mask + i);
      if (m == 0) {
        masked += 8;
        continue;
      }
      if (m != kOnesWord) {
        pairs(i, 8);
        continue;
      }
    }
    const uint64_t g = load8(gt + i), p = load8(pred + i);
    if (g == p) {
      if (g == kFreeWord) {
        free_pairs += 8;
        continue;
      }
      for (size_t l = 0; l < 8; ++l) {
        const uint32_t c = clamp_label(gt[i + l]);
        hist[l & 3][c * kLabelBins + c]++;
      }
      continue;
    }
    pairs(i, 8);
  }
  pairs(i, n - i);
}

double iou_from_counts(uint64_t seen, uint64_t positive, uint64_t correct, MetricConvention conv) {
  const uint64_t uni = seen + positive - correct;
  if (conv == MetricConvention::OccWorld) {
    if (seen == 0) return 1.0;
    return double(correct) / double(uni);
  }
  if (uni == 0) return std::numeric_limits<double>::quiet_NaN();
  return double(correct) / double(uni);
}

}  // namespace

std::string_view convention_name(MetricConvention c) {
  return c == MetricConvention::OccWorld ? "occworld" : "occ3d";
}

std::optional<MetricConvention> parse_convention(std::string_view name) {
  if (name == "occworld") return MetricConvention::OccWorld;
  if (name == "occ3d") return MetricConvention::Occ3D;
  return std::nullopt;
}

std::string convention_description(MetricConvention c) {
  if (c == MetricConvention::OccWorld)
    return "OccWorld convention: all voxels (no visibility mask), a class absent from the ground "
           "truth scores IoU 1";
  return "Occ3D convention: voxels with mask_camera = 1 only, a class absent from both prediction "
         "and ground truth is left out of the mean (nanmean)";
}

uint64_t ConfusionMatrix::seen(int c) const {
  uint64_t s = 0;
  for (int p = 0; p < K; ++p) s += at(c, p);
  return s;
}

uint64_t ConfusionMatrix::positive(int c) const {
  uint64_t s = 0;
  for (int g = 0; g < K; ++g) s += at(g, c);
  return s;
}

uint64_t ConfusionMatrix::total() const {
  uint64_t s = 0;
  for (uint64_t v : counts) s += v;
  return s;
}

void ConfusionMatrix::add(const uint8_t* gt, const uint8_t* pred, const uint8_t* mask, size_t n,
                          const std::string& where) {
  alignas(64) uint32_t hist[4][kBins];
  std::array<uint64_t, kBins> sum{};
  for (size_t start = 0; start < n; start += kBlock) {
    const size_t len = std::min(kBlock, n - start);
    for (auto& h : hist)
      for (auto& v : h) v = 0;
    uint64_t free_pairs = 0, masked = 0;
    count_block(gt + start, pred + start, mask ? mask + start : nullptr, len, hist, free_pairs,
                masked);
    for (int b = 0; b < kBins; ++b)
      sum[b] += uint64_t(hist[0][b]) + hist[1][b] + hist[2][b] + hist[3][b];
    sum[size_t(kFree) * kLabelBins + kFree] += free_pairs;
    sum[kMaskedBin] += masked;
  }
  // Step: reject labels > 17 before touching the matrix.
  for (int a = 0; a < kLabelBins; ++a) {
    if (sum[size_t(a) * kLabelBins + K] != 0 || sum[size_t(K) * kLabelBins + a] != 0)
      throw Error(where, "label outside 0..17 (17 = free) in an occupancy grid");
  }
  for (int g = 0; g < K; ++g)
    for (int p = 0; p < K; ++p) counts[size_t(g) * K + p] += sum[size_t(g) * kLabelBins + p];
}

void ConfusionMatrix::merge(const ConfusionMatrix& other) {
  for (size_t i = 0; i < counts.size(); ++i) counts[i] += other.counts[i];
}

double class_iou(const ConfusionMatrix& m, int c, MetricConvention conv) {
  return iou_from_counts(m.seen(c), m.positive(c), m.correct(c), conv);
}

double mean_iou(const ConfusionMatrix& m, MetricConvention conv) {
  double sum = 0;
  int n = 0;
  for (int c = 0; c < kNumSemanticClasses; ++c) {
    const double v = class_iou(m, c, conv);
    if (std::isnan(v)) continue;
    sum += v;
    ++n;
  }
  // Occ3D with nothing counted at all: numpy's nanmean of all-NaN is NaN.
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

double geometry_iou(const ConfusionMatrix& m, MetricConvention conv) {
  const uint64_t total = m.total();
  const uint64_t gt_free = m.seen(kFree), pred_free = m.positive(kFree);
  const uint64_t seen = total - gt_free, positive = total - pred_free;
  const uint64_t correct = total - gt_free - pred_free + m.at(kFree, kFree);
  return iou_from_counts(seen, positive, correct, conv);
}

OccupancyMetrics::OccupancyMetrics(int steps, MetricConvention conv)
    : convention_(conv), confusion_(size_t(steps > 0 ? steps : 0)), frames_(confusion_.size(), 0) {
  if (steps <= 0) throw Error("OccupancyMetrics", "step count must be positive");
}

void OccupancyMetrics::add(int step, const OccupancyGrid& pred, const OccupancyGrid& gt,
                           const std::string& where) {
  if (pred.spec != gt.spec)
    throw Error(where, "forecast grid layout differs from the ground truth's");
  if (pred.semantics.size() != pred.spec.count() || gt.semantics.size() != gt.spec.count())
    throw Error(where, "occupancy grid has the wrong number of voxels");
  const uint8_t* mask = nullptr;
  if (uses_camera_mask(convention_)) {
    if (!gt.has_camera_mask())
      throw Error(where,
                  "ground truth has no mask_camera, which the Occ3D convention needs "
                  "(use --convention occworld)");
    mask = gt.mask_camera.data();
  }
  add(step, pred.semantics.data(), gt.semantics.data(), mask, gt.semantics.size(), where);
}

void OccupancyMetrics::add(int step, const uint8_t* pred, const uint8_t* gt, const uint8_t* mask,
                           size_t n, const std::string& where) {
  if (step < 0 || step >= steps())
    throw Error(where,
                "step " + std::to_string(step) + " outside 0.." + std::to_string(steps() - 1));
  confusion_[size_t(step)].add(gt, pred, mask, n, where);
  frames_[size_t(step)]++;
}

void OccupancyMetrics::merge(const OccupancyMetrics& other) {
  if (other.steps() != steps() || other.convention_ != convention_)
    throw Error("OccupancyMetrics", "cannot merge accumulators of different steps or conventions");
  for (size_t s = 0; s < confusion_.size(); ++s) {
    confusion_[s].merge(other.confusion_[s]);
    frames_[s] += other.frames_[s];
  }
}

const ConfusionMatrix& OccupancyMetrics::confusion(int step) const {
  if (step < 0 || step >= steps()) throw Error("OccupancyMetrics", "step out of range");
  return confusion_[size_t(step)];
}

uint64_t OccupancyMetrics::frames(int step) const {
  if (step < 0 || step >= steps()) throw Error("OccupancyMetrics", "step out of range");
  return frames_[size_t(step)];
}

StepScores OccupancyMetrics::scores(int step) const {
  const ConfusionMatrix& m = confusion(step);
  StepScores s;
  s.miou = mean_iou(m, convention_);
  s.iou = geometry_iou(m, convention_);
  for (int c = 0; c < kNumSemanticClasses; ++c)
    s.class_iou[size_t(c)] = class_iou(m, c, convention_);
  s.frames = frames(step);
  s.voxels = m.total();
  return s;
}

}  // namespace occ
