// The tokenizer network from the inside (torch): shapes through every stage, the
// straight-through estimator, the class head's supervision, Lovasz-softmax against hand-computed
// values, state IO and resume == uninterrupted.
#include <algorithm>
#include <filesystem>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <unistd.h>

#include "model/internal/tokenizer_net.h"
#include "model/radix_order.h"
#include "model/train_tokenizer.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "tiny_config.h"

namespace fs = std::filesystem;
using namespace occ;
using namespace occ::model;
using namespace occ::model::testing;
namespace F = torch::nn::functional;

namespace {

std::vector<OccupancyGrid> crops(int n, int size = 32) {
  const OccupancyGrid full = read_labels_npz(real_sample());
  std::vector<OccupancyGrid> out;
  for (int i = 0; i < n; ++i) out.push_back(centre_crop(full, size, 9 * i - 12, 5 * i - 6));
  return out;
}

VoxelBatch batch_of(const std::vector<OccupancyGrid>& grids, const TokenizerConfig& c) {
  std::vector<const OccupancyGrid*> p;
  for (const auto& g : grids) p.push_back(&g);
  return make_voxel_batch(p, c);
}

// Lovasz-softmax as first written: one torch sort per present class (the reference the radix
// version must match).
torch::Tensor lovasz_reference(const torch::Tensor& probs, const torch::Tensor& labels) {
  std::vector<torch::Tensor> losses;
  for (int64_t c = 0; c < probs.size(1); ++c) {
    auto fg = (labels == c).to(torch::kFloat);
    if (fg.sum().item<double>() == 0) continue;
    auto errors = (fg - probs.select(1, c)).abs();
    auto [sorted, perm] = errors.sort(0, /*descending=*/true);
    auto fs_ = fg.index_select(0, perm);
    auto gts = fs_.sum();
    auto jaccard = 1 - (gts - fs_.cumsum(0)) / (gts + (1 - fs_).cumsum(0));
    jaccard = torch::cat({jaccard.slice(0, 0, 1), jaccard.slice(0, 1) - jaccard.slice(0, 0, -1)});
    losses.push_back(torch::dot(sorted, jaccard));
  }
  return torch::stack(losses).mean();
}

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("occ_model_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Tokenizer, ShapesThroughEveryStage) {
  configure_torch_threads();
  torch::manual_seed(0);
  const TokenizerConfig c = tiny_config();
  TokenizerNet net(c);
  const auto grids = crops(2);
  VoxelBatch b = batch_of(grids, c);
  const int64_t P = int64_t(grids[0].occupied_count() + grids[1].occupied_count());
  ASSERT_GT(P, 0);
  EXPECT_EQ(b.point_pillar.size(0), P);  // only non-free voxels become points
  EXPECT_EQ(b.labels.sizes(), (std::vector<int64_t>{2, 32, 32, 16}));

  auto pillars = net->encoder->pillars(b);  // (B, C0, X, Y)
  EXPECT_EQ(pillars.sizes(), (std::vector<int64_t>{2, 32, 32, 32}));
  // Empty pillars stay exactly zero: nothing is computed for free voxels.
  auto occupied_pillar = (b.labels != int64_t(kFree)).any(3);  // (B, X, Y)
  auto empty_features = pillars.permute({0, 2, 3, 1}).index({occupied_pillar.logical_not()});
  EXPECT_EQ(empty_features.abs().max().item<float>(), 0.f);

  auto z = net->encoder(b);  // (B, c, h, w)
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{2, 32, 8, 8}));
  Quantized q = net->quantizer(z);
  EXPECT_EQ(q.z_q.sizes(), z.sizes());
  EXPECT_EQ(q.indices.sizes(), (std::vector<int64_t>{2, 8, 8}));
  EXPECT_GE(q.indices.min().item<int64_t>(), 0);
  EXPECT_LT(q.indices.max().item<int64_t>(), 64);
  // The quantised values are codebook rows: the nearest ones.
  auto flat = z.permute({0, 2, 3, 1}).reshape({-1, 32});
  auto d = torch::cdist(flat, net->quantizer->codebook);
  EXPECT_TRUE(torch::equal(d.argmin(1), q.indices.reshape(-1)));
  EXPECT_TRUE(torch::allclose(q.z_q, net->quantizer->lookup(q.indices), 1e-5, 1e-6));

  auto feats = net->decoder(q.z_q);  // (B, Z, Cv, X, Y)
  EXPECT_EQ(feats.sizes(), (std::vector<int64_t>{2, 16, 8, 32, 32}));
  ForwardOut out = forward_net(net, b);
  EXPECT_EQ(out.geo_logits.sizes(), (std::vector<int64_t>{2 * 32 * 32 * 16, 2}));
  auto labels = predict_labels(net, out.voxel_features, out.geo_logits);
  EXPECT_EQ(labels.sizes(), (std::vector<int64_t>{2, 32, 32, 16}));
  // Free exactly where the voxel head says free; a semantic class (0..16) elsewhere.
  auto says_free = (out.geo_logits.argmax(1) == 0).view({2, 32, 32, 16});
  EXPECT_TRUE(torch::equal(labels == int64_t(kFree), says_free));
  // Decoding the token indices gives the same labels as the forward pass.
  EXPECT_TRUE(torch::equal(decode_tokens(net, q.indices), labels));
}

TEST(Tokenizer, SwinWindowsAndRelativeBias) {
  SwinBlock plain(32, 2, 4, 0, 2.0f, 8, 8), shifted(32, 2, 4, 2, 2.0f, 8, 8);
  EXPECT_FALSE(plain->mask.defined());
  ASSERT_TRUE(shifted->mask.defined());
  EXPECT_EQ(shifted->mask.sizes(), (std::vector<int64_t>{4, 16, 16}));
  // The top-left window was contiguous before the roll: nothing masked there.
  EXPECT_EQ(shifted->mask[0].abs().max().item<float>(), 0.f);
  // The bottom-right window mixes 4 regions: masked pairs exist.
  EXPECT_LT(shifted->mask[3].min().item<float>(), -50.f);
  // Relative positions: the diagonal is offset (0, 0), the table's centre.
  auto idx = plain->attn->bias_index;
  EXPECT_EQ(idx.sizes(), (std::vector<int64_t>{16, 16}));
  EXPECT_TRUE(torch::all(idx.diagonal() == 3 * 7 + 3).item<bool>());
  EXPECT_EQ(idx.max().item<int64_t>(), 7 * 7 - 1);
  // Windows do not mix: a change at (3, 3) leaves every other window's output untouched.
  torch::NoGradGuard ng;
  using torch::indexing::Slice;
  auto x = torch::randn({1, 32, 8, 8});
  auto x2 = x.clone();
  x2.index_put_({0, Slice(), 3, 3}, 5.0);
  auto diff = (plain(x2) - plain(x)).abs().sum(1)[0];  // (8, 8)
  EXPECT_GT(diff.index({Slice(0, 4), Slice(0, 4)}).sum().item<float>(), 0.f);
  EXPECT_EQ(diff.index({Slice(4, 8), Slice()}).sum().item<float>(), 0.f);
  EXPECT_EQ(diff.index({Slice(), Slice(4, 8)}).sum().item<float>(), 0.f);
  // The shifted block's window around (3, 3) spans rows and columns 2..5: it reaches across the
  // seams of the plain windows, but not further.
  auto sdiff = (shifted(x2) - shifted(x)).abs().sum(1)[0];
  EXPECT_GT(sdiff.index({Slice(4, 6), Slice(2, 6)}).sum().item<float>(), 0.f);
  EXPECT_EQ(sdiff.index({Slice(6, 8), Slice()}).sum().item<float>(), 0.f);
  EXPECT_EQ(sdiff.index({Slice(0, 2), Slice()}).sum().item<float>(), 0.f);
}

TEST(Tokenizer, StraightThroughPassesGradientsToTheEncoder) {
  torch::manual_seed(1);
  VectorQuantizer vq(16, 8, 0.25f);
  auto z = torch::randn({2, 8, 3, 3}, torch::requires_grad());
  Quantized q = vq(z);
  auto w = torch::randn_like(q.z_q);
  (q.z_q * w).sum().backward();
  // d(z_q)/dz is the identity: the gradient reaches z unchanged.
  EXPECT_TRUE(torch::allclose(z.grad(), w, 0, 0));
  // The codebook gets no gradient through the straight-through path, only via the embedding loss.
  EXPECT_FALSE(vq->codebook.grad().defined() && vq->codebook.grad().abs().sum().item<float>() != 0.f);
  z.mutable_grad().zero_();
  q = vq(z);
  q.embed_loss.backward();
  EXPECT_GT(vq->codebook.grad().abs().sum().item<float>(), 0.f);
  EXPECT_GT(z.grad().abs().sum().item<float>(), 0.f);  // commitment pulls the encoder
}

TEST(Tokenizer, ClassHeadIsNotSupervisedOnFreeVoxels) {
  torch::manual_seed(2);
  const TokenizerConfig c = tiny_config();
  TokenizerNet net(c);
  const auto grids = crops(1);
  VoxelBatch b = batch_of(grids, c);
  ForwardOut out = forward_net(net, b);
  out.voxel_features.retain_grad();
  LossTerms t = tokenizer_loss(net, b, out);
  (t.ce_sem + t.lovasz_sem).backward();
  auto g = out.voxel_features.grad().abs().sum(2).permute({0, 2, 3, 1});  // (B, X, Y, Z)
  auto free = b.labels == int64_t(kFree);
  EXPECT_EQ(g.index({free}).max().item<float>(), 0.f);
  EXPECT_GT(g.index({free.logical_not()}).min().item<float>(), 0.f);
}

TEST(Tokenizer, ClassWeightsWeightBothCrossEntropies) {
  torch::manual_seed(2);
  TokenizerConfig c = tiny_config();
  TokenizerNet net(c);
  const auto grids = crops(1);
  VoxelBatch b = batch_of(grids, c);
  ForwardOut out = forward_net(net, b);
  torch::NoGradGuard no_grad;

  // The references, written out: per-voxel BCE / CE terms, weighted by the label's weight.
  auto labels = b.labels.reshape(-1).to(torch::kLong);  // (V)
  auto occupied = labels != int64_t(kFree);
  auto margin = out.geo_logits.select(1, 1) - out.geo_logits.select(1, 0);
  auto bce = F::binary_cross_entropy_with_logits(margin, occupied.to(torch::kFloat),
                                                 F::BinaryCrossEntropyWithLogitsFuncOptions().reduction(torch::kNone));
  auto idx = occupied.nonzero().squeeze(1);
  auto target = labels.index_select(0, idx);
  auto logits = net->class_head->forward(gather_voxel_features(out.voxel_features, idx));
  auto ce = F::cross_entropy(logits, target, F::CrossEntropyFuncOptions().reduction(torch::kNone));  // (N)

  std::vector<float> w(kNumSemanticClasses);
  for (int k = 0; k < kNumSemanticClasses; ++k) w[size_t(k)] = 0.5f + 0.25f * float(k % 5);
  std::vector<float> w_free(w);
  w_free.push_back(1.f);
  auto per_voxel = torch::tensor(w_free).index_select(0, labels);
  auto per_target = torch::tensor(w).index_select(0, target);

  const LossTerms plain = tokenizer_loss(net, b, out);
  net->config.sem_class_weights = w;
  net->config.geo_class_weights = w;
  const LossTerms weighted = tokenizer_loss(net, b, out);
  EXPECT_NEAR(plain.ce_geo.item<double>(), bce.mean().item<double>(), 1e-6);
  // Geometry: a mean over all voxels, free ones at weight 1; semantics: a weighted mean.
  EXPECT_NEAR(weighted.ce_geo.item<double>(), (bce * per_voxel).mean().item<double>(), 1e-6);
  EXPECT_NEAR(weighted.ce_sem.item<double>(), ((ce * per_target).sum() / per_target.sum()).item<double>(), 1e-5);
  EXPECT_GT(std::abs(weighted.ce_sem.item<double>() - plain.ce_sem.item<double>()), 1e-4);
  // The Lovasz terms and the embedding loss do not change.
  EXPECT_EQ(weighted.lovasz_sem.item<double>(), plain.lovasz_sem.item<double>());
  EXPECT_EQ(weighted.embed.item<double>(), plain.embed.item<double>());
}

TEST(Tokenizer, DecisionRulesThresholdTheVoxelHeadAndCorrectTheClassPrior) {
  torch::manual_seed(3);
  TokenizerConfig c = tiny_config();
  c.sem_class_weights.resize(kNumSemanticClasses);
  for (int k = 0; k < kNumSemanticClasses; ++k) c.sem_class_weights[size_t(k)] = 1.f + float(k % 4) * 2.f;
  TokenizerNet net(c);
  const auto grids = crops(1);
  VoxelBatch b = batch_of(grids, c);
  torch::NoGradGuard no_grad;
  ForwardOut out = forward_net(net, b);
  auto margin = out.geo_logits.select(1, 1) - out.geo_logits.select(1, 0);  // (V)
  auto all = torch::arange(margin.size(0));
  auto logits = net->class_head->forward(gather_voxel_features(out.voxel_features, all)).to(torch::kFloat);  // (V, 17)
  auto log_w = torch::tensor(c.sem_class_weights).log();
  auto expect = [&](float m, float tau) {  // the rule written out over every voxel
    auto cls = (logits - tau * log_w).argmax(1).to(torch::kUInt8);
    return torch::where(margin > m, cls, torch::full_like(cls, int64_t(kFree)));
  };
  const std::vector<DecisionRule> rules = {{0.f, 0.f}, {0.f, 1.f}, {-0.5f, 0.5f}, {0.3f, 1.f}};
  const auto got = predict_labels_at(net, out.voxel_features, out.geo_logits, rules);
  ASSERT_EQ(got.size(), rules.size());
  for (size_t i = 0; i < rules.size(); ++i)
    EXPECT_TRUE(got[i].reshape(-1).equal(expect(rules[i].occupied_margin, rules[i].class_prior_correction))) << i;
  // The correction changes some labels (else this test would not see it), and predict_labels
  // follows the config's rule.
  EXPECT_FALSE(got[0].equal(got[1]));
  net->config.class_prior_correction = 0.5f;
  net->config.occupied_margin = -0.5f;
  EXPECT_TRUE(predict_labels(net, out.voxel_features, out.geo_logits).equal(got[2]));
}

TEST(Lovasz, HandComputedBinaryCase) {
  // p(occupied) = 0.8, 0.4, 0.3 for labels 1, 0, 1. Class 1: errors 0.7 (fg), 0.4, 0.2 (fg),
  // Jaccard gradient 1/2, 1/6, 1/3 -> 0.48333; class 0: same order, gradient 1/2, 1/2, 0 -> 0.55.
  auto p1 = torch::tensor({0.8, 0.4, 0.3}, torch::kFloat);
  auto probs = torch::stack({1 - p1, p1}, 1);
  auto labels = torch::tensor({1, 0, 1}, torch::kLong);
  EXPECT_NEAR(lovasz_softmax(probs, labels).item<double>(), (0.35 + 0.4 / 6 + 0.2 / 3 + 0.55) / 2, 1e-6);
}

TEST(Lovasz, HandComputedMultiClassSkipsAbsentClasses) {
  auto probs = torch::tensor({{0.7, 0.2, 0.1}, {0.25, 0.65, 0.1}, {0.5, 0.4, 0.1}, {0.1, 0.8, 0.1}}, torch::kFloat);
  auto labels = torch::tensor({0, 1, 1, 0}, torch::kLong);
  // Class 0: errors sorted 0.9 (fg), 0.5, 0.3 (fg), 0.25 with Jaccard gradient 1/2, 1/6, 1/3, 0
  // -> 0.63333. Class 1: 0.8, 0.6 (fg), 0.35 (fg), 0.2 with 1/3, 1/3, 1/3, 0 -> 0.58333.
  // Class 2 is absent and does not count.
  EXPECT_NEAR(lovasz_softmax(probs, labels).item<double>(), (0.45 + 0.5 / 6 + 0.1 + (0.8 + 0.6 + 0.35) / 3) / 2, 1e-6);
  // A perfect prediction has zero loss; a confidently wrong one the maximum, 1.
  auto perfect = torch::one_hot(labels, 3).to(torch::kFloat);
  EXPECT_NEAR(lovasz_softmax(perfect, labels).item<double>(), 0.0, 1e-7);
  auto wrong = torch::one_hot(torch::tensor({2, 2, 2, 2}, torch::kLong), 3).to(torch::kFloat);
  EXPECT_NEAR(lovasz_softmax(wrong, labels).item<double>(), 1.0, 1e-6);
}

TEST(Tokenizer, WeightsRoundTripAndBadFilesAreRejected) {
  torch::manual_seed(3);
  const TokenizerConfig c = tiny_config();
  TokenizerNet a(c);
  const SafeTensors st = tokenizer_weights(a, DType::F32, {{"step", "0"}});
  const std::vector<uint8_t> bytes = serialize_safetensors(st);
  TokenizerNet b = load_tokenizer_weights(parse_safetensors(bytes.data(), bytes.size(), "w"), "w");
  auto pa = a->named_parameters(true), pb = b->named_parameters(true);
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  SafeTensors wrong = st;
  wrong.metadata["format"] = "something-else";
  EXPECT_THROW(load_tokenizer_weights(wrong, "w"), Error);
  SafeTensors missing = st;
  missing.tensors.erase("quantizer.codebook");
  try {
    load_tokenizer_weights(missing, "w.safetensors");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing tensor quantizer.codebook"), std::string::npos) << e.what();
  }
  SafeTensors reshaped = st;
  reshaped.tensors["voxel_head.weight"].shape = {1, 16};
  EXPECT_THROW(load_tokenizer_weights(reshaped, "w"), Error);
}

TEST(Tokenizer, ResumeEqualsUninterrupted) {
  const fs::path dir = temp_dir("resume");
  write_text_atomic(dir / "tiny.json", tiny_config_json());
  const FrameSource train = memory_frames(crops(3), "crops");
  TrainTokenizerOptions o;
  o.config = (dir / "tiny.json").string();
  o.steps = 6;
  o.batch = 2;
  o.lr = 2e-3;
  o.warmup = 2;
  o.val_every = 0;
  o.checkpoint_every = 100;
  o.seed = 5;
  o.out = dir / "full";
  train_tokenizer(o, train, {});

  o.out = dir / "split";
  int calls = 0;
  TrainCallbacks stop_after_3;
  stop_after_3.should_stop = [&] { return ++calls == 3; };
  EXPECT_EQ(train_tokenizer(o, train, {}, stop_after_3).steps_done, 3);
  o.resume = true;
  EXPECT_EQ(train_tokenizer(o, train, {}).steps_done, 6);

  const SafeTensors full = read_safetensors(checkpoint_path(dir / "full"));
  const SafeTensors split = read_safetensors(checkpoint_path(dir / "split"));
  ASSERT_EQ(full.tensors.size(), split.tensors.size());
  for (const auto& [name, t] : full.tensors) EXPECT_EQ(t.bytes, split.tensors.at(name).bytes) << name;
  EXPECT_EQ(full.metadata.at("step"), "6");
  // Dead codes were revived along the way, so revival is part of what resumes exactly.
  EXPECT_EQ(full.metadata.at("revived"), split.metadata.at("revived"));
  EXPECT_GT(std::stoi(full.metadata.at("revived")), 0);
  // A later leg may change the loss weights; they are kept in the checkpoint's config.
  TokenizerConfig reweighted = tiny_config();
  reweighted.sem_class_weights.assign(kNumSemanticClasses, 2.f);
  write_text_atomic(dir / "reweighted.json", reweighted.to_json());
  o.config = (dir / "reweighted.json").string();
  o.steps = 7;
  EXPECT_EQ(train_tokenizer(o, train, {}).steps_done, 7);
  const SafeTensors leg = read_safetensors(checkpoint_path(dir / "split"));
  EXPECT_EQ(TokenizerConfig::from_json(leg.metadata.at("config"), "ckpt").sem_class_weights, reweighted.sem_class_weights);
  // ... but not the network: that is an error naming the key, and the checkpoint stays.
  TokenizerConfig wider = tiny_config();
  wider.codebook_size = 128;
  write_text_atomic(dir / "wider.json", wider.to_json());
  o.config = (dir / "wider.json").string();
  o.steps = 8;
  try {
    train_tokenizer(o, train, {});
    ADD_FAILURE() << "a resume with another codebook size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"codebook_size\" differs"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_safetensors(checkpoint_path(dir / "split")).metadata.at("step"), "7");
  // Resuming without a checkpoint is an error naming the file.
  o.out = dir / "none";
  EXPECT_THROW(train_tokenizer(o, train, {}), Error);
  fs::remove_all(dir);
}

TEST(Tokenizer, InitFineTunesFromWeightsAsANewRun) {
  const fs::path dir = temp_dir("init");
  write_text_atomic(dir / "tiny.json", tiny_config_json());
  const FrameSource train = memory_frames(crops(3), "crops");
  TrainTokenizerOptions o;
  o.config = (dir / "tiny.json").string();
  o.steps = 3;
  o.batch = 2;
  o.lr = 2e-3;
  o.warmup = 1;
  o.val_every = 0;
  o.checkpoint_every = 100;
  o.seed = 5;
  o.out = dir / "base";
  train_tokenizer(o, train, {});
  const SafeTensors base = read_safetensors(exported_weights_path(dir / "base"));

  // A step at a learning rate far below fp16's resolution (the loop refuses 0) from --init: the
  // exported weights are the init file's (fp16 in, fp16 out), so the codebook is kept, not
  // re-seeded from the first batch as a fresh run's is. (Only the usage EMA moves.)
  o.init = exported_weights_path(dir / "base");
  o.config.clear();
  o.out = dir / "tuned0";
  o.steps = 1;
  o.lr = 1e-20;
  train_tokenizer(o, train, {});
  const SafeTensors same = read_safetensors(exported_weights_path(dir / "tuned0"));
  ASSERT_EQ(base.tensors.size(), same.tensors.size());
  for (const auto& [name, t] : base.tensors)
    if (name != "quantizer.usage") EXPECT_EQ(t.bytes, same.tensors.at(name).bytes) << name;
  o.lr = 2e-3;

  // Steps from --init start at 0 and move the weights; the codebook starts from the init file's.
  o.out = dir / "tuned";
  o.steps = 2;
  EXPECT_EQ(train_tokenizer(o, train, {}).steps_done, 2);
  const SafeTensors tuned = read_safetensors(checkpoint_path(dir / "tuned"));
  EXPECT_EQ(tuned.metadata.at("step"), "2");
  EXPECT_NE(tuned.tensors.at("quantizer.codebook").bytes, base.tensors.at("quantizer.codebook").bytes);

  // With --resume, or a network that differs, or a missing file: errors naming the file.
  o.resume = true;
  try {
    train_tokenizer(o, train, {});
    ADD_FAILURE() << "--init with --resume was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be combined with --resume"), std::string::npos) << e.what();
  }
  o.resume = false;
  TokenizerConfig wider = tiny_config();
  wider.codebook_size = 128;
  write_text_atomic(dir / "wider.json", wider.to_json());
  o.config = (dir / "wider.json").string();
  o.out = dir / "wider";
  try {
    train_tokenizer(o, train, {});
    ADD_FAILURE() << "--init with another codebook size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"codebook_size\" differs"), std::string::npos) << e.what();
  }
  o.config.clear();
  o.init = dir / "missing.safetensors";
  try {
    train_tokenizer(o, train, {});
    ADD_FAILURE() << "a missing --init file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.safetensors"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(RadixOrder, MatchesAStableDescendingSortAndRejectsUnsortableKeys) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (int64_t n : {0, 1, 2, 7, 1000, 70000}) {
    std::vector<float> keys(static_cast<size_t>(n));
    for (auto& k : keys) k = u(rng);
    // Ties, zeros and ones: what saturated probabilities give.
    for (int64_t i = 0; i < n; i += 5) keys[size_t(i)] = keys[size_t(i / 2)];
    for (int64_t i = 3; i < n; i += 97) keys[size_t(i)] = (i % 2) ? 0.f : 1.f;
    std::vector<int64_t> expect(static_cast<size_t>(n)), got(static_cast<size_t>(n), -1);
    std::iota(expect.begin(), expect.end(), 0);
    std::stable_sort(expect.begin(), expect.end(), [&](int64_t a, int64_t b) { return keys[size_t(a)] > keys[size_t(b)]; });
    ASSERT_TRUE(descending_order(keys.data(), n, got.data()));
    EXPECT_EQ(got, expect) << "n = " << n;
  }
  std::vector<int64_t> order(3);
  const float negative[3] = {0.5f, -0.25f, 1.f}, nan[3] = {0.5f, std::nanf(""), 1.f}, minus_zero[3] = {0.5f, -0.f, 1.f};
  EXPECT_FALSE(descending_order(negative, 3, order.data()));
  EXPECT_FALSE(descending_order(nan, 3, order.data()));
  EXPECT_FALSE(descending_order(minus_zero, 3, order.data()));
}

TEST(Lovasz, RadixVersionMatchesTheSortReferenceOnALargeCase) {
  torch::manual_seed(6);
  auto logits = torch::randn({20000, 17}) * 3;
  auto probs = torch::softmax(logits, 1);
  auto labels = torch::randint(0, 12, {20000}, torch::kLong);  // classes 12..16 absent
  EXPECT_NEAR(lovasz_softmax(probs, labels).item<double>(), lovasz_reference(probs, labels).item<double>(), 1e-5);
  auto geo = torch::softmax(torch::randn({50000, 2}) * 2, 1);
  auto occupied = torch::randint(0, 2, {50000}, torch::kLong);
  EXPECT_NEAR(lovasz_softmax(geo, occupied).item<double>(), lovasz_reference(geo, occupied).item<double>(), 1e-5);
  // The gradient reaches the probabilities like the reference's does.
  auto p1 = probs.clone().requires_grad_(true), p2 = probs.clone().requires_grad_(true);
  lovasz_softmax(p1, labels).backward();
  lovasz_reference(p2, labels).backward();
  EXPECT_TRUE(torch::allclose(p1.grad(), p2.grad(), 1e-5, 1e-7));
}

TEST(Tokenizer, FastPathsMatchTheirPlainForms) {
  torch::manual_seed(7);
  const TokenizerConfig c = tiny_config();
  TokenizerNet net(c);
  const auto grids = crops(2);
  VoxelBatch b = batch_of(grids, c);
  torch::NoGradGuard ng;
  // Pillar features from the (height, label) table equal the per-point MLP, max-pooled.
  auto& pe = net->encoder->pillars;
  auto points = torch::cat({pe->height_embed(b.point_height), pe->label_embed(b.point_label)}, 1);
  auto f = torch::relu(pe->fc2(torch::relu(pe->fc1(points))));
  auto ref = torch::zeros({b.batch * c.grid_x * c.grid_y, f.size(1)})
                 .scatter_reduce(0, b.point_pillar.unsqueeze(1).expand({-1, f.size(1)}), f, "amax", true)
                 .view({b.batch, c.grid_x, c.grid_y, -1})
                 .permute({0, 3, 1, 2});
  EXPECT_TRUE(torch::allclose(pe(b), ref, 1e-5, 1e-6));
  // The channel-first voxel head and gather equal the head on (B, X, Y, Z, Cv) features.
  auto feats = net->decoder(net->quantizer(net->encoder(b)).z_q);  // (B, Z, Cv, X, Y)
  auto per_voxel = feats.permute({0, 3, 4, 1, 2}).reshape({-1, c.voxel_channels});  // (V, Cv)
  EXPECT_TRUE(torch::allclose(voxel_logits(net, feats), net->voxel_head(per_voxel), 1e-5, 1e-6));
  auto idx = torch::randint(0, per_voxel.size(0), {5000}, torch::kLong);
  EXPECT_TRUE(torch::equal(gather_voxel_features(feats, idx), per_voxel.index_select(0, idx)));
  // The geometry losses through the logit margin equal the two-class softmax forms.
  ForwardOut out = forward_net(net, b);
  LossTerms t = tokenizer_loss(net, b, out);
  auto occupied = (b.labels.reshape(-1) != int64_t(kFree)).to(torch::kLong);
  EXPECT_NEAR(t.ce_geo.item<double>(), torch::nn::functional::cross_entropy(out.geo_logits, occupied).item<double>(), 1e-5);
  EXPECT_NEAR(t.lovasz_geo.item<double>(),
              lovasz_reference(torch::softmax(out.geo_logits, 1), occupied).item<double>(), 1e-5);
}
