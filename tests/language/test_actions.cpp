// The action vocabulary: bin fitting, encode/decode round trips, clamping, NaN, files.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "language/actions.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/generator.h"
#include "test_util.h"

namespace occ::language {
namespace {

// Driving-like displacements: forward 0..7 m per step, lateral +-0.6 m.
std::vector<Eigen::Vector2d> sample_offsets(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> fwd(0.0, 7.0), lat(-0.6, 0.6);
  std::vector<Eigen::Vector2d> v;
  for (int i = 0; i < n; ++i) v.emplace_back(fwd(rng), lat(rng));
  return v;
}

double max_gap(const std::vector<double>& c) {
  double g = 0;
  for (size_t i = 1; i < c.size(); ++i) g = std::max(g, c[i] - c[i - 1]);
  return g;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ActionBins, FitGivesSortedCentresInsideTheDataRange) {
  const auto offsets = sample_offsets(5000, 1);
  const ActionBins b = fit_action_bins(offsets, 64, "test");
  ASSERT_EQ(b.bins_per_axis(), 64);
  ASSERT_EQ(b.token_count(), 128);
  for (size_t i = 1; i < b.x.size(); ++i) {
    EXPECT_GT(b.x[i], b.x[i - 1]);
    EXPECT_GT(b.y[i], b.y[i - 1]);
  }
  EXPECT_GE(b.x.front(), 0.0);
  EXPECT_LE(b.x.back(), 7.0);
  EXPECT_LE(b.x_min, b.x.front());
  EXPECT_GE(b.x_max, b.x.back());
  // Uniform data: k-means centres are close to uniform, 7 m / 64 apart.
  EXPECT_NEAR(max_gap(b.x), 7.0 / 64, 0.05);
  EXPECT_EQ(b.samples, 5000u);
  // Deterministic.
  EXPECT_EQ(fit_action_bins(offsets, 64, "test").fingerprint(), b.fingerprint());
}

TEST(ActionBins, FewDistinctValuesStillGiveStrictlyIncreasingBins) {
  std::vector<Eigen::Vector2d> offsets(100, Eigen::Vector2d(5.0, 0.0));
  offsets[0] = {4.0, 0.0};
  const ActionBins b = fit_action_bins(offsets, 8, "test");
  for (size_t i = 1; i < b.x.size(); ++i) EXPECT_GT(b.x[i], b.x[i - 1]);
  for (size_t i = 1; i < b.y.size(); ++i) EXPECT_GT(b.y[i], b.y[i - 1]);
  // The observed values are centres, so they round-trip exactly.
  const auto enc = encode_waypoints(b, {{5.0, 0.0}, {9.0, 0.0}});
  const auto dec = decode_waypoints(b, enc.tokens);
  EXPECT_NEAR(dec[0].x(), 5.0, 1e-12);
  EXPECT_NEAR(dec[1].x(), 9.0, 1e-12);
  EXPECT_NEAR(dec[1].y(), 0.0, 1e-12);
  // Two values a few ulps apart (one value up to rounding, as rotated constant offsets of a
  // converted real info file give): no midpoint fits between them, the bins still increase.
  std::vector<Eigen::Vector2d> near(50, Eigen::Vector2d(2.5, 1e-17));
  for (size_t i = 0; i < 25; ++i) near[i] = {1.5, std::nextafter(1e-17, 1.0)};
  const ActionBins nb = fit_action_bins(near, 8, "test");
  for (size_t i = 1; i < nb.y.size(); ++i) EXPECT_GT(nb.y[i], nb.y[i - 1]);
  const auto nd = decode_waypoints(nb, encode_waypoints(nb, {{2.5, 1e-17}}).tokens);
  EXPECT_NEAR(nd[0].y(), 1e-17, 1e-12);
}

TEST(ActionBins, RoundTripStaysWithinHalfABinAtEveryStep) {
  const ActionBins b = fit_action_bins(sample_offsets(20000, 2), 32, "test");
  const double hx = 0.5 * max_gap(b.x), hy = 0.5 * max_gap(b.y);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> fwd(0.2, 6.8), lat(-0.5, 0.5);
  double worst = 0;
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<Eigen::Vector2d> pts;
    Eigen::Vector2d p = Eigen::Vector2d::Zero();
    for (int t = 0; t < kFutureSteps; ++t) pts.push_back(p += Eigen::Vector2d(fwd(rng), lat(rng)));
    const EncodedActions enc = encode_waypoints(b, pts);
    ASSERT_EQ(enc.tokens.size(), 2u * kFutureSteps);
    EXPECT_EQ(enc.clamped, 0);
    const auto dec = decode_waypoints(b, enc.tokens);
    for (int t = 0; t < kFutureSteps; ++t) {
      // Error feedback: the error does not grow with t.
      EXPECT_LE(std::abs(dec[size_t(t)].x() - pts[size_t(t)].x()), hx + 1e-12);
      EXPECT_LE(std::abs(dec[size_t(t)].y() - pts[size_t(t)].y()), hy + 1e-12);
      worst = std::max(worst, (dec[size_t(t)] - pts[size_t(t)]).norm());
    }
    for (size_t i = 0; i < enc.tokens.size(); ++i) {
      EXPECT_EQ(enc.tokens[i] < b.bins_per_axis(), i % 2 == 0);  // x, y, x, y, ...
    }
  }
  EXPECT_GT(worst, 0.0);
}

TEST(ActionBins, OutOfRangeClampsAndIsCounted) {
  const ActionBins b = fit_action_bins(sample_offsets(2000, 3), 16, "test");
  const EncodedActions far = encode_waypoints(b, {{100.0, 0.0}});
  EXPECT_EQ(far.clamped, 1);
  EXPECT_EQ(far.tokens[0], b.bins_per_axis() - 1);  // the last x bin
  const EncodedActions side = encode_waypoints(b, {{3.0, 0.1}, {6.0, -50.0}});
  EXPECT_EQ(side.clamped, 1);                    // y of step 2
  EXPECT_EQ(side.tokens[3], b.bins_per_axis());  // the first y bin
  // Error feedback keeps asking for the unreached rest: each later step clamps too.
  EXPECT_EQ(encode_waypoints(b, {{100.0, 0.0}, {100.0, 0.0}}).clamped, 2);
  const EncodedActions in = encode_waypoints(b, {{3.0, 0.1}});
  EXPECT_EQ(in.clamped, 0);
}

TEST(ActionBins, NanAndInfinityAreErrors) {
  const ActionBins b = fit_action_bins(sample_offsets(200, 4), 8, "test");
  EXPECT_NE(error_of([&] {
              encode_waypoints(b, {{1.0, 0.0}, {NAN, 0.0}}, "plan.json");
            }).find("plan.json: waypoint 2 is not finite"),
            std::string::npos);
  EXPECT_THROW(encode_waypoints(b, {{INFINITY, 0.0}}), Error);
  std::vector<Eigen::Vector2d> bad = sample_offsets(10, 5);
  bad[3].y() = NAN;
  EXPECT_NE(error_of([&] { fit_action_bins(bad, 4, "fit"); }).find("displacement 3"),
            std::string::npos);
}

TEST(ActionBins, DecodeRejectsMalformedTokens) {
  const ActionBins b = fit_action_bins(sample_offsets(200, 6), 8, "test");
  EXPECT_THROW(decode_waypoints(b, {0}), Error);      // odd count
  EXPECT_THROW(decode_waypoints(b, {8, 8}), Error);   // y bin in an x slot
  EXPECT_THROW(decode_waypoints(b, {0, 3}), Error);   // x bin in a y slot
  EXPECT_THROW(decode_waypoints(b, {0, 16}), Error);  // past 2N
  EXPECT_THROW(decode_waypoints(b, {-1, 8}), Error);
  EXPECT_NO_THROW(decode_waypoints(b, {7, 15}));
  EXPECT_THROW(fit_action_bins(sample_offsets(10, 1), 1, "test"), Error);
  EXPECT_THROW(fit_action_bins({}, 8, "test"), Error);
}

TEST(ActionBins, FileRoundTripAndCorruptFilesNameTheFile) {
  test::LanguageTempDir dir;
  ActionBins b = fit_action_bins(sample_offsets(1000, 8), 12, "test");
  b.dataset = "/data/x";
  b.split = "train";
  const auto path = dir.path() / "actions.json";
  write_action_bins(path, b);
  const ActionBins r = read_action_bins(path);
  EXPECT_EQ(r.x, b.x);
  EXPECT_EQ(r.y, b.y);
  EXPECT_EQ(r.fingerprint(), b.fingerprint());
  EXPECT_EQ(r.split, "train");

  std::string text = read_file(path);
  const auto at = text.find("\"centres\"");
  ASSERT_NE(at, std::string::npos);
  // Edit one centre: the fingerprint no longer matches.
  std::string edited = text;
  const auto digit = edited.find_first_of("123456789", at + 12);
  edited[digit] = edited[digit] == '9' ? '8' : char(edited[digit] + 1);
  write_text_atomic(path, edited);
  EXPECT_NE(error_of([&] { read_action_bins(path); }).find(path.string()), std::string::npos);
  write_text_atomic(path, "{\"format\": \"occllama-action-bins\"");
  EXPECT_NE(error_of([&] { read_action_bins(path); }).find("not valid JSON"), std::string::npos);
  write_text_atomic(path, "{\"format\": \"something else\"}");
  EXPECT_NE(error_of([&] { read_action_bins(path); }).find("not an action-bins file"),
            std::string::npos);
  ActionBins unsorted = b;
  std::swap(unsorted.x[2], unsorted.x[3]);
  EXPECT_THROW(write_action_bins(path, unsorted), Error);
  EXPECT_THROW(read_action_bins(dir.path() / "missing.json"), Error);
}

// The bar on a generated dataset: mean round-trip error under 0.05 m at 3 s with the
// default N.
TEST(ActionBins, DefaultBinsMeetTheRoundTripBarOnGeneratedScenes) {
  GeneratorOptions g;
  g.scenes = 3;
  g.frames = 40;
  g.seed = 1;
  g.threads = 2;
  g.lidar_mask = g.camera_mask = false;
  Dataset d;
  for (int i = 0; i < g.scenes; ++i) {
    d.scenes.push_back(generate_scene(g, i).scene);
    d.splits["train"].push_back(d.scenes.back().name);
  }
  const ActionBins b =
      fit_action_bins(ego_step_offsets(d, "train", "gen"), kDefaultActionBins, "gen");
  const ActionRoundTrip rt = measure_round_trip(b, d, "train", "gen");
  EXPECT_GT(rt.count[2], 50u);
  EXPECT_LT(rt.mean[2], 0.05);
  EXPECT_LT(rt.mean[0], 0.05);
  EXPECT_EQ(rt.clamped, 0u);
  EXPECT_THROW(ego_step_offsets(d, "val", "gen"), Error);  // unknown split
  d.splits["val"] = {};
  EXPECT_THROW(ego_step_offsets(d, "val", "gen"), Error);  // empty split
}

}  // namespace
}  // namespace occ::language
