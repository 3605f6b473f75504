// The tokenizer as users run it (public API only): overfitting one frame, and the shipped
// default weights on the real Occ3D frame.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <unistd.h>

#include "analysis/occupancy_metrics.h"
#include "model/tokenizer.h"
#include "model/train_tokenizer.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "tiny_config.h"

namespace fs = std::filesystem;
using namespace occ;
using namespace occ::model;
using namespace occ::model::testing;

namespace {

// Bounds set from measurement (docs/MODEL.md): the tiny config reaches 95 mIoU on its frame in
// about N steps; the shipped weights score this on the real frame.
constexpr int kOverfitSteps = 300;
// The shipped weights: 42,000 steps on solid towns + 9,000 on LiDAR-labelled ones (docs/MODEL.md).
// The old weights (0.221 / 0.488) fail the IoU floor.
constexpr double kShippedIouFloor = 0.26;   // measured 0.273 (all voxels)
constexpr double kShippedMiouFloor = 0.49;  // measured 0.5175, OccWorld convention
constexpr float kShippedMargin = -0.5f, kShippedCorrection = 0.5f;  // its rule, tuned on LiDAR calib scenes

StepScores recon_scores(const OccupancyGrid& pred, const OccupancyGrid& gt) {
  OccupancyMetrics m = OccupancyMetrics::reconstruction(MetricConvention::OccWorld);
  m.add(0, pred, gt, "test");
  return m.scores(0);
}
}  // namespace

// A tokenizer that can memorise one frame is wired right end to end (encoder, codes, decoder,
// heads, losses, optimiser); one that cannot within the step bound has a bug.
TEST(TokenizerSlow, OverfitsASingleFrame) {
  const fs::path dir = fs::temp_directory_path() / ("occ_overfit_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_text_atomic(dir / "tiny.json", tiny_config_json());
  const OccupancyGrid frame = centre_crop(read_labels_npz(real_sample()), 32);
  const FrameSource one = memory_frames({frame}, "one frame");
  TrainTokenizerOptions o;
  o.config = (dir / "tiny.json").string();
  o.steps = kOverfitSteps;
  o.batch = 1;
  o.lr = 3e-3;
  o.warmup = 10;
  o.val_every = 25;
  o.val_frames = 1;
  o.checkpoint_every = 1000;
  o.out = dir / "run";
  double best = 0;
  int reached_at = -1;
  TrainCallbacks cb;
  cb.on_validation = [&](const ValidationResult& v) {
    best = std::max(best, v.miou);
    if (v.miou >= 0.95 && reached_at < 0) reached_at = v.step;
  };
  cb.should_stop = [&] { return reached_at >= 0; };
  const TrainResult r = train_tokenizer(o, one, one, cb);
  std::printf("overfit: best recon mIoU %.2f, 95 reached at step %d (bound %d)\n", 100 * best, reached_at, kOverfitSteps);
  EXPECT_GE(best, 0.95) << "best recon mIoU " << best << " after " << r.steps_done << " steps";
  // The exported fp16 weights reconstruct it as well through the public API.
  const SceneTokenizer tok = SceneTokenizer::load(r.weights);
  const StepScores s = recon_scores(tok.reconstruct(frame), frame);
  EXPECT_GE(s.miou, 0.93);
  fs::remove_all(dir);
}

TEST(TokenizerSlow, ShippedWeightsReconstructTheRealFrame) {
  const fs::path weights = default_tokenizer_weights();
  ASSERT_TRUE(fs::exists(weights)) << weights << " is shipped with the repository";
  const SceneTokenizer tok = SceneTokenizer::load(weights);
  EXPECT_EQ(tok.config().tokens_x(), 25);
  EXPECT_EQ(tok.config().tokens_y(), 25);
  const OccupancyGrid gt = read_labels_npz(real_sample());
  const TokenGrid tokens = tok.encode(gt);
  ASSERT_EQ(tokens.codes.size(), 625u);
  for (int32_t c : tokens.codes) ASSERT_TRUE(c >= 0 && c < tok.codebook_size());
  const OccupancyGrid recon = tok.decode(tokens);
  const StepScores s = recon_scores(recon, gt);
  EXPECT_GE(s.iou, kShippedIouFloor) << "IoU " << s.iou;
  EXPECT_GE(s.miou, kShippedMiouFloor) << "mIoU " << s.miou;
  // Deterministic: the same frame gives the same tokens and the same reconstruction.
  EXPECT_EQ(tok.encode(gt).codes, tokens.codes);
  EXPECT_EQ(tok.reconstruct(gt).semantics, recon.semantics);
}

// The sweep behind `occ train thresholds` gives what reconstruct() gives under each rule, and
// weights saved with a tuned rule carry it.
TEST(TokenizerSlow, DecisionRuleSweepMatchesReconstructAndSavedWeightsKeepIt) {
  SceneTokenizer tok = SceneTokenizer::load(default_tokenizer_weights());
  const OccupancyGrid gt = read_labels_npz(real_sample());
  const std::vector<DecisionRule> rules = {{0.5f, 0.f}, {-1.f, 0.f}, {0.f, 0.f}, {1e4f, 0.f}};
  const std::vector<OccupancyGrid> swept = tok.reconstruct_under(gt, rules);
  ASSERT_EQ(swept.size(), rules.size());
  const DecisionRule shipped = tok.config().decision_rule();
  for (size_t i = 0; i < rules.size(); ++i) {
    tok.set_decision_rule(rules[i]);
    EXPECT_EQ(swept[i].semantics, tok.reconstruct(gt).semantics) << "margin " << rules[i].occupied_margin;
  }
  // A higher threshold keeps a subset of the voxels: fewer occupied, none at all past every logit.
  EXPECT_GT(swept[1].occupied_count(), swept[2].occupied_count());
  EXPECT_GT(swept[2].occupied_count(), swept[0].occupied_count());
  EXPECT_EQ(swept[3].occupied_count(), 0u);
  EXPECT_THROW(tok.set_decision_rule({std::nanf(""), 0.f}), Error);

  const fs::path dir = fs::temp_directory_path() / ("occ_rule_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  tok.set_decision_rule({-1.f, 0.f});
  tok.save(dir / "tuned.safetensors", {{"note", "tuned"}});
  const SceneTokenizer back = SceneTokenizer::load(dir / "tuned.safetensors");
  EXPECT_EQ(back.config().occupied_margin, -1.f);
  EXPECT_EQ(back.metadata().at("note"), "tuned");
  EXPECT_EQ(back.metadata().at("step"), tok.metadata().at("step"));
  EXPECT_EQ(back.reconstruct(gt).semantics, swept[1].semantics);
  EXPECT_EQ(shipped.occupied_margin, kShippedMargin);  // the shipped rule, as docs/MODEL.md says
  EXPECT_EQ(shipped.class_prior_correction, kShippedCorrection);
  fs::remove_all(dir);
}
