// Occupancy metrics: hand-computed cases, the two conventions, accumulation over the set, and
// properties (perfect = 100 %, symmetry, label checks) on random and real grids.
#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "analysis/occupancy_metrics.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace {

using u8v = std::vector<uint8_t>;
constexpr auto OW = MetricConvention::OccWorld;
constexpr auto O3 = MetricConvention::Occ3D;

ConfusionMatrix matrix_of(const u8v& gt, const u8v& pred, const u8v* mask = nullptr) {
  ConfusionMatrix m;
  m.add(gt.data(), pred.data(), mask ? mask->data() : nullptr, gt.size());
  return m;
}

// gt   = 0 0 1 17 17 4      class 0: seen 2 pos 1 correct 1 -> 1/2
// pred = 0 1 1 17  4 4      class 1: seen 1 pos 2 correct 1 -> 1/2; class 4 likewise 1/2
//                           occupied: gt {0,1,2,5}, pred {0,1,2,4,5}, both 4 -> 4/5
const u8v kGt = {0, 0, 1, 17, 17, 4};
const u8v kPred = {0, 1, 1, 17, 4, 4};

TEST(ConfusionMatrix, CountsByHand) {
  const ConfusionMatrix m = matrix_of(kGt, kPred);
  EXPECT_EQ(m.total(), 6u);
  EXPECT_EQ(m.at(0, 0), 1u);
  EXPECT_EQ(m.at(0, 1), 1u);
  EXPECT_EQ(m.at(1, 1), 1u);
  EXPECT_EQ(m.at(17, 17), 1u);
  EXPECT_EQ(m.at(17, 4), 1u);
  EXPECT_EQ(m.at(4, 4), 1u);
  EXPECT_EQ(m.seen(0), 2u);
  EXPECT_EQ(m.positive(1), 2u);
  EXPECT_EQ(m.positive(4), 2u);
  EXPECT_EQ(m.correct(4), 1u);
}

TEST(OccupancyMetrics, HandComputedOccWorld) {
  const ConfusionMatrix m = matrix_of(kGt, kPred);
  EXPECT_DOUBLE_EQ(class_iou(m, 0, OW), 0.5);
  EXPECT_DOUBLE_EQ(class_iou(m, 1, OW), 0.5);
  EXPECT_DOUBLE_EQ(class_iou(m, 4, OW), 0.5);
  // The 14 classes absent from the ground truth score 1 under OccWorld.
  EXPECT_DOUBLE_EQ(class_iou(m, 7, OW), 1.0);
  EXPECT_NEAR(mean_iou(m, OW), (3 * 0.5 + 14 * 1.0) / 17, 1e-15);
  EXPECT_DOUBLE_EQ(geometry_iou(m, OW), 0.8);
}

TEST(OccupancyMetrics, HandComputedOcc3D) {
  const ConfusionMatrix m = matrix_of(kGt, kPred);
  EXPECT_TRUE(std::isnan(class_iou(m, 7, O3)));
  EXPECT_DOUBLE_EQ(mean_iou(m, O3), 0.5);  // nanmean over classes 0, 1, 4
  EXPECT_DOUBLE_EQ(geometry_iou(m, O3), 0.8);
}

TEST(OccupancyMetrics, AbsentButPredictedClassPerConvention) {
  // Class 2 never in the ground truth but predicted once.
  const u8v gt = {0, 17, 17}, pred = {0, 2, 17};
  const ConfusionMatrix m = matrix_of(gt, pred);
  EXPECT_DOUBLE_EQ(class_iou(m, 2, OW), 1.0);  // OccWorld: seen == 0 -> 1, false positive ignored
  EXPECT_DOUBLE_EQ(class_iou(m, 2, O3), 0.0);  // Occ3D: 0 / (0 + 1 - 0)
  EXPECT_DOUBLE_EQ(mean_iou(m, O3), 0.5);      // classes 0 (1.0) and 2 (0.0)
  EXPECT_DOUBLE_EQ(mean_iou(m, OW), 1.0);
}

TEST(OccupancyMetrics, CameraMaskUnderOcc3DOnly) {
  OccupancyGrid gt = OccupancyGrid::empty(), pred = OccupancyGrid::empty();
  gt.mask_camera.assign(gt.spec.count(), 1);
  // A wrong voxel outside the camera mask, a right one inside.
  const size_t wrong = gt.spec.index(0, 0, 0), right = gt.spec.index(100, 100, 3);
  gt.semantics[wrong] = 4;
  gt.mask_camera[wrong] = 0;
  gt.semantics[right] = pred.semantics[right] = 4;
  OccupancyMetrics ow(1, OW), o3(1, O3);
  ow.add(0, pred, gt);
  o3.add(0, pred, gt);
  EXPECT_DOUBLE_EQ(ow.scores(0).class_iou[4], 0.5);
  EXPECT_DOUBLE_EQ(o3.scores(0).class_iou[4], 1.0);
  EXPECT_EQ(o3.scores(0).voxels, gt.spec.count() - 1);
  EXPECT_EQ(ow.scores(0).voxels, gt.spec.count());
  gt.mask_camera.clear();
  EXPECT_THROW(o3.add(0, pred, gt, "x"), Error);
}

TEST(OccupancyMetrics, AccumulatesOverTheSetNotPerFrame) {
  // Frame A: class 0 perfect (1 voxel). Frame B: seen 3, positive 1, correct 1.
  OccupancyMetrics m(1, O3);
  const u8v ga = {0, 17}, pa = {0, 17};
  const u8v gb = {0, 0, 0, 17}, pb = {0, 17, 17, 17};
  m.add(0, pa.data(), ga.data(), nullptr, ga.size());
  m.add(0, pb.data(), gb.data(), nullptr, gb.size());
  // Pooled: seen 4, positive 2, correct 2 -> 0.5 (a per-frame mean would give (1 + 1/3) / 2).
  EXPECT_DOUBLE_EQ(m.scores(0).class_iou[0], 0.5);
  EXPECT_EQ(m.frames(0), 2u);
}

TEST(OccupancyMetrics, StepsAreIndependentAndMergeAdds) {
  OccupancyMetrics a(6, OW), b(6, OW);
  const u8v g = {4, 17}, p = {4, 4};
  a.add(1, p.data(), g.data(), nullptr, 2);
  b.add(1, g.data(), g.data(), nullptr, 2);
  b.add(5, g.data(), g.data(), nullptr, 2);
  a.merge(b);
  EXPECT_EQ(a.frames(1), 2u);
  EXPECT_EQ(a.frames(5), 1u);
  EXPECT_EQ(a.frames(0), 0u);
  EXPECT_DOUBLE_EQ(a.scores(1).class_iou[4], 2.0 / 3.0);  // seen 2, positive 3, correct 2
  EXPECT_THROW(a.add(6, p.data(), g.data(), nullptr, 2), Error);
  EXPECT_THROW(a.merge(OccupancyMetrics(6, O3)), Error);
}

TEST(OccupancyMetrics, LabelAbove17IsRejectedAndNotCounted) {
  ConfusionMatrix m;
  const u8v gt = {0, 18}, pred = {0, 0};
  EXPECT_THROW(m.add(gt.data(), pred.data(), nullptr, 2, "frame.npz"), Error);
  EXPECT_EQ(m.total(), 0u);
  try {
    m.add(pred.data(), gt.data(), nullptr, 2, "frame.npz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame.npz"), std::string::npos);
  }
}

// Naive reference: the definition, one voxel at a time.
TEST(OccupancyMetrics, MatchesNaiveReferenceOnRandomGrids) {
  std::mt19937 rng(7);
  const size_t n = 200 * 200 * 16 + 3;  // odd length exercises the tail loop
  u8v gt(n), pred(n), mask(n);
  std::uniform_int_distribution<int> label(0, 17), coin(0, 3);
  for (size_t i = 0; i < n; ++i) {
    gt[i] = uint8_t(coin(rng) ? 17 : label(rng));
    pred[i] = uint8_t(coin(rng) == 0 ? gt[i] : (coin(rng) ? 17 : label(rng)));
    mask[i] = uint8_t(coin(rng) != 0);
  }
  for (bool masked : {false, true}) {
    const ConfusionMatrix m = matrix_of(gt, pred, masked ? &mask : nullptr);
    std::array<uint64_t, 18> seen{}, pos{}, cor{};
    for (size_t i = 0; i < n; ++i) {
      if (masked && !mask[i]) continue;
      seen[gt[i]]++;
      pos[pred[i]]++;
      cor[gt[i]] += gt[i] == pred[i];
    }
    for (int c = 0; c < 18; ++c) {
      EXPECT_EQ(m.seen(c), seen[size_t(c)]);
      EXPECT_EQ(m.positive(c), pos[size_t(c)]);
      EXPECT_EQ(m.correct(c), cor[size_t(c)]);
      const double ref =
          double(cor[size_t(c)]) / double(seen[size_t(c)] + pos[size_t(c)] - cor[size_t(c)]);
      EXPECT_NEAR(class_iou(m, c, O3), ref, 1e-12);
    }
  }
}

// Structured grids exercise every fast path of the counting kernel: words free in both, equal
// words, differing words, and mask words that are all 0, all 1 or mixed.
TEST(OccupancyMetrics, MatchesNaiveReferenceOnStructuredGrids) {
  std::mt19937 rng(11);
  const size_t n = 200 * 200 * 16;
  u8v gt(n, 17), pred, mask(n, 1);
  std::uniform_int_distribution<int> label(0, 16), coin(0, 99);
  for (size_t i = 0; i < n; ++i)
    if (i % 16 < 3 || coin(rng) < 2) gt[i] = uint8_t(label(rng));
  pred = gt;
  for (size_t i = 0; i < n; ++i)
    if (coin(rng) < 4) pred[i] = uint8_t(coin(rng) < 50 ? 17 : label(rng));
  for (size_t w = 0; w < n / 8; ++w) {
    const int kind = coin(rng);
    for (size_t l = 0; l < 8; ++l)
      mask[w * 8 + l] = uint8_t(kind < 30 ? 0 : kind < 60 ? (coin(rng) < 50) : 1);
  }
  for (bool masked : {false, true}) {
    const ConfusionMatrix m = matrix_of(gt, pred, masked ? &mask : nullptr);
    std::array<uint64_t, 18 * 18> ref{};
    for (size_t i = 0; i < n; ++i)
      if (!masked || mask[i]) ref[size_t(gt[i]) * 18 + pred[i]]++;
    EXPECT_EQ(m.counts, ref);
  }
}

TEST(OccupancyMetrics, IoUIsSymmetricUnderSwappingPredictionAndTruth) {
  std::mt19937 rng(3);
  u8v a(5000), b(5000);
  std::uniform_int_distribution<int> label(0, 17);
  for (size_t i = 0; i < a.size(); ++i) {
    a[i] = uint8_t(label(rng));
    b[i] = uint8_t(i % 3 ? a[i] : label(rng));
  }
  const ConfusionMatrix ab = matrix_of(a, b), ba = matrix_of(b, a);
  for (int c = 0; c < 18; ++c) EXPECT_DOUBLE_EQ(class_iou(ab, c, O3), class_iou(ba, c, O3));
  EXPECT_DOUBLE_EQ(mean_iou(ab, O3), mean_iou(ba, O3));
  EXPECT_DOUBLE_EQ(geometry_iou(ab, O3), geometry_iou(ba, O3));
  EXPECT_DOUBLE_EQ(geometry_iou(ab, OW), geometry_iou(ba, OW));
}

TEST(OccupancyMetrics, RealFramePerfectForecastScores100AndCountsMatchFacts) {
  const std::filesystem::path path =
      std::filesystem::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const OccupancyGrid g = read_labels_npz(path);
  for (MetricConvention c : {OW, O3}) {
    OccupancyMetrics m = OccupancyMetrics::reconstruction(c);
    m.add(0, g, g);
    EXPECT_DOUBLE_EQ(m.scores(0).miou, 1.0);
    EXPECT_DOUBLE_EQ(m.scores(0).iou, 1.0);
  }
  OccupancyMetrics ow = OccupancyMetrics::reconstruction(OW);
  ow.add(0, g, g);
  // FACTS.md section 1's histogram of this frame.
  const ConfusionMatrix& cm = ow.confusion(0);
  EXPECT_EQ(cm.seen(11), 8433u);
  EXPECT_EQ(cm.seen(16), 18699u);
  EXPECT_EQ(cm.seen(17), 600908u);
  OccupancyMetrics o3 = OccupancyMetrics::reconstruction(O3);
  o3.add(0, g, g);
  EXPECT_EQ(o3.scores(0).voxels, 43355u);  // camera-visible voxels
  // An all-free prediction: IoU 0, and every class present in the truth scores 0.
  OccupancyMetrics z = OccupancyMetrics::reconstruction(OW);
  z.add(0, OccupancyGrid::empty(), g);
  EXPECT_DOUBLE_EQ(z.scores(0).iou, 0.0);
  EXPECT_DOUBLE_EQ(z.scores(0).class_iou[11], 0.0);
  EXPECT_DOUBLE_EQ(z.scores(0).class_iou[2], 1.0);  // bicycle absent from this frame
}

TEST(OccupancyMetrics, ConventionNames) {
  EXPECT_EQ(parse_convention("occ3d"), O3);
  EXPECT_EQ(parse_convention("occworld"), OW);
  EXPECT_FALSE(parse_convention("x"));
  EXPECT_NE(convention_description(O3).find("mask_camera"), std::string::npos);
}

}  // namespace
}  // namespace occ
