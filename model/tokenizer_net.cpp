// The tokenizer network, its loss and its state IO. Shapes are written beside the tensors.
#include "model/internal/tokenizer_net.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <numeric>
#include <thread>

#include "model/radix_order.h"
#include "scenes/error.h"

namespace occ::model {

namespace F = torch::nn::functional;
using torch::indexing::Slice;

namespace {

int group_count(int channels) {
  for (int g : {8, 4, 2})
    if (channels % g == 0) return g;
  return 1;
}

// LayerNorm refuses bf16 input under autocast: normalise in fp32.
torch::Tensor layer_norm_fp32(torch::nn::LayerNorm& norm, const torch::Tensor& x) {
  return norm(x.to(torch::kFloat));
}

// (B, h, w, C) -> (B * nW, ws * ws, C), windows in row-major order of their grid.
torch::Tensor window_partition(const torch::Tensor& x, int ws) {
  const int64_t B = x.size(0), h = x.size(1), w = x.size(2), C = x.size(3);
  return x.view({B, h / ws, ws, w / ws, ws, C}).permute({0, 1, 3, 2, 4, 5}).reshape({-1, ws * ws, C});
}

// Inverse of window_partition.
torch::Tensor window_merge(const torch::Tensor& windows, int ws, int64_t B, int64_t h, int64_t w) {
  const int64_t C = windows.size(2);
  return windows.view({B, h / ws, w / ws, ws, ws, C}).permute({0, 1, 3, 2, 4, 5}).reshape({B, h, w, C});
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Batching: non-free voxels -> pseudo points.

VoxelBatch make_voxel_batch(const std::vector<const OccupancyGrid*>& grids, const TokenizerConfig& config) {
  const int64_t B = int64_t(grids.size());
  const int X = config.grid_x, Y = config.grid_y, Z = config.grid_z;
  std::vector<int64_t> pillar, height, label;
  size_t total = 0;
  for (const OccupancyGrid* g : grids) total += g->occupied_count();
  pillar.reserve(total);
  height.reserve(total);
  label.reserve(total);
  auto labels = torch::empty({B, X, Y, Z}, torch::kUInt8);
  uint8_t* dst = labels.data_ptr<uint8_t>();
  for (int64_t b = 0; b < B; ++b) {
    const OccupancyGrid& g = *grids[size_t(b)];
    if (g.spec.nx != X || g.spec.ny != Y || g.spec.nz != Z)
      throw Error("tokenizer", "grid of " + std::to_string(g.spec.nx) + " x " + std::to_string(g.spec.ny) + " x " +
                                   std::to_string(g.spec.nz) + " does not match the config's " + std::to_string(X) +
                                   " x " + std::to_string(Y) + " x " + std::to_string(Z));
    const uint8_t* s = g.semantics.data();
    std::memcpy(dst + size_t(b) * g.spec.count(), s, g.spec.count());
    for (int i = 0; i < X; ++i)
      for (int j = 0; j < Y; ++j) {
        const size_t base = (size_t(i) * Y + j) * Z;
        for (int k = 0; k < Z; ++k) {
          const uint8_t l = s[base + k];
          if (l == kFree) continue;
          if (l > kFree) throw Error("tokenizer", "label " + std::to_string(l) + " is out of range 0..17");
          pillar.push_back((b * X + i) * Y + j);
          height.push_back(k);
          label.push_back(l);
        }
      }
  }
  auto to_tensor = [](const std::vector<int64_t>& v) {
    return torch::from_blob(const_cast<int64_t*>(v.data()), {int64_t(v.size())}, torch::kLong).clone();
  };
  return VoxelBatch{B, to_tensor(pillar), to_tensor(height), to_tensor(label), labels};
}

// ---------------------------------------------------------------------------------------------
// Encoder.

PillarEncoderImpl::PillarEncoderImpl(const TokenizerConfig& c)
    : grid_x(c.grid_x), grid_y(c.grid_y), channels(c.encoder_channels.front()) {
  height_embed = register_module("height_embed", torch::nn::Embedding(c.grid_z, c.height_embed));
  label_embed = register_module("label_embed", torch::nn::Embedding(kNumSemanticClasses, c.label_embed));
  fc1 = register_module("fc1", torch::nn::Linear(c.height_embed + c.label_embed, c.point_hidden));
  fc2 = register_module("fc2", torch::nn::Linear(c.point_hidden, channels));
}

torch::Tensor PillarEncoderImpl::forward(const VoxelBatch& batch) {
  const int64_t B = batch.batch;
  // A point's feature depends on its (height, label) pair only: run the MLP once over the Z x 17
  // table of pairs and gather per point (the same function, ~150x fewer rows than points).
  const int64_t Z = height_embed->weight.size(0), L = label_embed->weight.size(0);
  auto pair_height = torch::arange(Z, torch::kLong).repeat_interleave(L);                      // (Z * L)
  auto pair_label = torch::arange(L, torch::kLong).repeat({Z});                                // (Z * L)
  auto pairs = torch::cat({height_embed(pair_height), label_embed(pair_label)}, 1);           // (Z * L, eh + el)
  auto table = torch::relu(fc2(torch::relu(fc1(pairs))));                                     // (Z * L, C0)
  auto f = table.index_select(0, batch.point_height * L + batch.point_label);                 // (P, C0)
  // Max-pool per pillar by scatter: only the P points are touched, never the free voxels.
  auto pillars = torch::zeros({B * grid_x * grid_y, channels}, f.options());                       // (B*X*Y, C0)
  auto index = batch.point_pillar.unsqueeze(1).expand({-1, channels});
  pillars = pillars.scatter_reduce(0, index, f, "amax", /*include_self=*/true);
  return pillars.view({B, grid_x, grid_y, channels}).permute({0, 3, 1, 2}).contiguous();  // (B, C0, X, Y)
}

ResBlockImpl::ResBlockImpl(int ch) {
  norm1 = register_module("norm1", torch::nn::GroupNorm(group_count(ch), ch));
  conv1 = register_module("conv1", torch::nn::Conv2d(torch::nn::Conv2dOptions(ch, ch, 3).padding(1)));
  norm2 = register_module("norm2", torch::nn::GroupNorm(group_count(ch), ch));
  conv2 = register_module("conv2", torch::nn::Conv2d(torch::nn::Conv2dOptions(ch, ch, 3).padding(1)));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  auto h = conv1(F::silu(norm1(x.to(torch::kFloat))));
  h = conv2(F::silu(norm2(h.to(torch::kFloat))));
  return x + h;
}

WindowAttentionImpl::WindowAttentionImpl(int ch, int nh, int ws) : channels(ch), heads(nh), window(ws) {
  qkv = register_module("qkv", torch::nn::Linear(ch, 3 * ch));
  proj = register_module("proj", torch::nn::Linear(ch, ch));
  bias_table = register_parameter("bias_table", torch::randn({(2 * ws - 1) * (2 * ws - 1), nh}) * 0.02);
  // bias_index[a][b] = relative offset of window positions a and b, flattened into the table.
  auto idx = torch::empty({ws * ws, ws * ws}, torch::kLong);
  auto acc = idx.accessor<int64_t, 2>();
  for (int a = 0; a < ws * ws; ++a)
    for (int b = 0; b < ws * ws; ++b) {
      const int di = a / ws - b / ws + ws - 1, dj = a % ws - b % ws + ws - 1;
      acc[a][b] = di * (2 * ws - 1) + dj;
    }
  bias_index = register_buffer("bias_index", idx);
}

torch::Tensor WindowAttentionImpl::forward(const torch::Tensor& x, const torch::Tensor& mask) {
  const int64_t Bn = x.size(0), N = x.size(1), d = channels / heads;
  auto qkv_ = qkv(x).view({Bn, N, 3, heads, d}).permute({2, 0, 3, 1, 4});  // (3, Bn, heads, N, d)
  auto q = qkv_[0] * (1.0 / std::sqrt(double(d))), k = qkv_[1], v = qkv_[2];
  auto attn = q.matmul(k.transpose(-2, -1));  // (Bn, heads, N, N)
  auto bias = bias_table.index_select(0, bias_index.view(-1)).view({N, N, heads}).permute({2, 0, 1});  // (heads, N, N)
  attn = attn + bias.unsqueeze(0);
  if (mask.defined()) {
    const int64_t nW = mask.size(0);
    attn = (attn.view({Bn / nW, nW, heads, N, N}) + mask.unsqueeze(1).unsqueeze(0)).view({Bn, heads, N, N});
  }
  attn = torch::softmax(attn.to(torch::kFloat), -1).to(v.scalar_type());
  auto out = attn.matmul(v).transpose(1, 2).reshape({Bn, N, channels});  // (Bn, N, C)
  return proj(out);
}

SwinBlockImpl::SwinBlockImpl(int ch, int nh, int ws, int sh, float mlp_ratio, int h, int w) : window(ws), shift(sh) {
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({ch})));
  attn = register_module("attn", WindowAttention(ch, nh, ws));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({ch})));
  const int hidden = std::max(1, int(std::lround(ch * mlp_ratio)));
  fc1 = register_module("fc1", torch::nn::Linear(ch, hidden));
  fc2 = register_module("fc2", torch::nn::Linear(hidden, ch));
  if (shift > 0) {
    // Regions of the rolled map that were not neighbours before the roll get -100 (Swin).
    auto region = torch::zeros({1, h, w, 1});
    float id = 0;
    const std::pair<int64_t, int64_t> spans[3] = {{0, -ws}, {-ws, -sh}, {-sh, 0}};
    for (auto [h0, h1] : spans)
      for (auto [w0, w1] : spans) {
        auto hs = Slice(h0 < 0 ? h + h0 : h0, h1 <= 0 ? h + h1 : h1);
        auto wsl = Slice(w0 < 0 ? w + w0 : w0, w1 <= 0 ? w + w1 : w1);
        region.index_put_({0, hs, wsl, 0}, id);
        id += 1;
      }
    auto ids = window_partition(region, ws).squeeze(2);  // (nW, N)
    auto m = ids.unsqueeze(1) - ids.unsqueeze(2);        // (nW, N, N)
    mask = register_buffer("mask", torch::where(m != 0, torch::full_like(m, -100.0f), torch::zeros_like(m)));
  }
}

torch::Tensor SwinBlockImpl::forward(const torch::Tensor& x_bchw) {
  const int64_t B = x_bchw.size(0), h = x_bchw.size(2), w = x_bchw.size(3);
  auto x = x_bchw.permute({0, 2, 3, 1});  // (B, h, w, C)
  auto y = layer_norm_fp32(norm1, x);
  if (shift > 0) y = torch::roll(y, {-shift, -shift}, {1, 2});
  auto win = attn(window_partition(y, window), mask);  // (B * nW, N, C)
  y = window_merge(win, window, B, h, w);
  if (shift > 0) y = torch::roll(y, {shift, shift}, {1, 2});
  x = x + y;
  x = x + fc2(F::gelu(fc1(layer_norm_fp32(norm2, x))));
  return x.permute({0, 3, 1, 2}).contiguous();  // (B, C, h, w)
}

EncoderImpl::EncoderImpl(const TokenizerConfig& c) {
  pillars = register_module("pillars", PillarEncoder(c));
  down = register_module("down", torch::nn::Sequential());
  for (int s = 0; s < c.stages(); ++s) {
    const int cin = c.encoder_channels[size_t(s)], cout = c.encoder_channels[size_t(s) + 1];
    down->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, cout, 3).stride(2).padding(1)));
    down->push_back(torch::nn::SiLU());
    // Residual blocks only from quarter resolution down: half resolution is where time goes.
    if (s > 0) down->push_back(ResBlock(cout));
  }
  to_latent = register_module("to_latent", torch::nn::Conv2d(torch::nn::Conv2dOptions(c.encoder_channels.back(),
                                                                                      c.latent_channels, 1)));
  swin = register_module("swin", torch::nn::ModuleList());
  for (int b = 0; b < c.swin_blocks; ++b)
    swin->push_back(SwinBlock(c.latent_channels, c.swin_heads, c.swin_window, (b % 2) ? c.swin_window / 2 : 0,
                              c.swin_mlp_ratio, c.tokens_x(), c.tokens_y()));
}

torch::Tensor EncoderImpl::forward(const VoxelBatch& batch) {
  auto x = pillars(batch);  // (B, C0, X, Y)
  if (!down->is_empty()) x = down->forward(x);  // (B, Cs, h, w)
  x = to_latent(x);         // (B, c, h, w)
  for (const auto& m : *swin) x = m->as<SwinBlock>()->forward(x);
  return x;
}

// ---------------------------------------------------------------------------------------------
// Quantiser.

VectorQuantizerImpl::VectorQuantizerImpl(int k, int ch, float beta) : codes(k), channels(ch), commitment(beta) {
  codebook = register_parameter("codebook", torch::empty({k, ch}).uniform_(-1.0 / k, 1.0 / k));
  // Usage starts at 0: a code the data never picks is revived at the first revival.
  usage = register_buffer("usage", torch::zeros({k}));
  initialised = register_buffer("initialised", torch::zeros({}));
}

Quantized VectorQuantizerImpl::forward(const torch::Tensor& z) {
  const int64_t B = z.size(0), h = z.size(2), w = z.size(3);
  auto flat = z.permute({0, 2, 3, 1}).reshape({-1, channels}).to(torch::kFloat);  // (M, c)
  torch::Tensor idx;
  {
    torch::NoGradGuard no_grad;
    auto dist = flat.pow(2).sum(1, true) - 2 * flat.matmul(codebook.t()) + codebook.pow(2).sum(1).unsqueeze(0);  // (M, K)
    idx = dist.argmin(1);  // (M)
  }
  auto q = codebook.index_select(0, idx);  // (M, c)
  auto embed = F::mse_loss(q, flat.detach()) + commitment * F::mse_loss(flat, q.detach());
  auto st = flat + (q - flat).detach();  // straight-through: value q, gradient to flat
  torch::Tensor perplexity;
  {
    torch::NoGradGuard no_grad;
    auto p = torch::bincount(idx, {}, codes).to(torch::kFloat) / double(idx.size(0));
    perplexity = torch::exp(-(p * torch::log(p + 1e-10)).sum());
  }
  return Quantized{st.view({B, h, w, channels}).permute({0, 3, 1, 2}).contiguous(), idx.view({B, h, w}), embed,
                   perplexity};
}

torch::Tensor VectorQuantizerImpl::lookup(const torch::Tensor& indices) {
  const int64_t B = indices.size(0), h = indices.size(1), w = indices.size(2);
  return codebook.index_select(0, indices.reshape(-1)).view({B, h, w, channels}).permute({0, 3, 1, 2}).contiguous();
}

namespace {
// `n` distinct row numbers of [0, m) (with repeats only when m < n), from `rng`.
std::vector<int64_t> pick_rows(int64_t m, int64_t n, std::mt19937_64& rng) {
  std::vector<int64_t> rows(static_cast<size_t>(m));
  std::iota(rows.begin(), rows.end(), 0);
  std::vector<int64_t> out;
  while (int64_t(out.size()) < n) {
    for (int64_t i = m - 1; i > 0; --i) std::swap(rows[size_t(i)], rows[size_t(rng() % uint64_t(i + 1))]);
    for (int64_t r : rows) {
      if (int64_t(out.size()) == n) break;
      out.push_back(r);
    }
  }
  return out;
}
}  // namespace

void VectorQuantizerImpl::init_from(const torch::Tensor& z_flat, std::mt19937_64& rng) {
  torch::NoGradGuard no_grad;
  auto rows = pick_rows(z_flat.size(0), codes, rng);
  auto idx = torch::from_blob(rows.data(), {int64_t(rows.size())}, torch::kLong).clone();
  codebook.copy_(z_flat.detach().to(torch::kFloat).index_select(0, idx));
  initialised.fill_(1.0);
}

int VectorQuantizerImpl::revive(const torch::Tensor& z_flat, float threshold, std::mt19937_64& rng) {
  torch::NoGradGuard no_grad;
  auto dead = (usage < threshold).nonzero().squeeze(1);  // (D)
  const int64_t n = dead.size(0);
  if (n == 0) return 0;
  auto rows = pick_rows(z_flat.size(0), n, rng);
  auto idx = torch::from_blob(rows.data(), {n}, torch::kLong).clone();
  codebook.index_copy_(0, dead, z_flat.detach().to(torch::kFloat).index_select(0, idx));
  usage.index_fill_(0, dead, 0.05f);  // ~160 steps of grace before it can be declared dead again
  return int(n);
}

void VectorQuantizerImpl::update_usage(const torch::Tensor& indices) {
  torch::NoGradGuard no_grad;
  auto used = (torch::bincount(indices.reshape(-1), {}, codes) > 0).to(torch::kFloat);
  usage.mul_(0.99).add_(used, 0.01);
}

// ---------------------------------------------------------------------------------------------
// Decoder and heads.

DecoderImpl::DecoderImpl(const TokenizerConfig& c) : grid_z(c.grid_z), voxel_channels(c.voxel_channels) {
  from_latent = register_module(
      "from_latent", torch::nn::Conv2d(torch::nn::Conv2dOptions(c.latent_channels, c.decoder_channels[0], 3).padding(1)));
  latent_block = register_module("latent_block", ResBlock(c.decoder_channels[0]));
  up = register_module("up", torch::nn::Sequential());
  for (int s = 0; s + 1 < c.stages(); ++s) {
    const int cin = c.decoder_channels[size_t(s)], cout = c.decoder_channels[size_t(s) + 1];
    up->push_back(torch::nn::Upsample(
        torch::nn::UpsampleOptions().scale_factor(std::vector<double>{2.0, 2.0}).mode(torch::kNearest)));
    up->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, cout, 3).padding(1)));
    up->push_back(torch::nn::SiLU());
    // No residual block at half resolution, where a block would cost as much as all others.
    if (s + 2 < c.stages()) up->push_back(ResBlock(cout));
  }
  // The last x2 up-sampling and the height restoration are one 1x1 conv to 2 x 2 x Z x Cv
  // channels at half resolution followed by a pixel shuffle: no dense conv ever runs at full
  // resolution, where the cost would be four times higher.
  to_voxels = register_module(
      "to_voxels",
      torch::nn::Conv2d(torch::nn::Conv2dOptions(c.decoder_channels.back(), 4 * c.grid_z * c.voxel_channels, 1)));
}

torch::Tensor DecoderImpl::forward(const torch::Tensor& z_q) {
  auto x = latent_block(from_latent(z_q));  // (B, D0, h, w)
  if (!up->is_empty()) x = up->forward(x);  // (B, Dn, X / 2, Y / 2)
  x = F::silu(F::pixel_shuffle(to_voxels(x), F::PixelShuffleFuncOptions(2)));  // (B, Z * Cv, X, Y)
  const int64_t B = x.size(0), X = x.size(2), Y = x.size(3);
  return x.view({B, grid_z, voxel_channels, X, Y});  // (B, Z, Cv, X, Y)
}

torch::Tensor voxel_logits(TokenizerNet& net, const torch::Tensor& voxel_features) {
  const int64_t B = voxel_features.size(0), Z = voxel_features.size(1), Cv = voxel_features.size(2),
                X = voxel_features.size(3), Y = voxel_features.size(4);
  auto& head = net->voxel_head;
  auto logits = torch::matmul(head->weight, voxel_features.reshape({B * Z, Cv, X * Y}));  // (B * Z, 2, X * Y)
  logits = logits + head->bias.view({1, 2, 1});
  return logits.view({B, Z, 2, X, Y}).permute({0, 3, 4, 1, 2}).reshape({-1, 2}).to(torch::kFloat);  // (V, 2)
}

torch::Tensor gather_voxel_features(const torch::Tensor& voxel_features, const torch::Tensor& index) {
  const int64_t Z = voxel_features.size(1), Cv = voxel_features.size(2), X = voxel_features.size(3),
                Y = voxel_features.size(4);
  // index = ((b * X + x) * Y + y) * Z + z; the element (b, z, c, x, y) sits at
  // ((b * Z + z) * Cv + c) * X * Y + x * Y + y.
  auto z = index.remainder(Z);
  auto column = index.div(Z, "floor");  // b * X * Y + x * Y + y
  auto b = column.div(X * Y, "floor");
  auto xy = column - b * (X * Y);
  auto base = (b * Z + z) * (Cv * X * Y) + xy;                                                 // (N)
  auto offsets = base.unsqueeze(1) + torch::arange(Cv, torch::kLong).mul(X * Y).unsqueeze(0);  // (N, Cv)
  return voxel_features.contiguous().take(offsets);                                           // (N, Cv)
}

TokenizerNetImpl::TokenizerNetImpl(const TokenizerConfig& c) : config(c) {
  c.validate("tokenizer config");
  encoder = register_module("encoder", Encoder(c));
  quantizer = register_module("quantizer", VectorQuantizer(c.codebook_size, c.latent_channels, c.commitment));
  decoder = register_module("decoder", Decoder(c));
  voxel_head = register_module("voxel_head", torch::nn::Linear(c.voxel_channels, 2));
  class_head = register_module("class_head", torch::nn::Sequential(torch::nn::Linear(c.voxel_channels, c.class_hidden),
                                                                   torch::nn::SiLU(),
                                                                   torch::nn::Linear(c.class_hidden, kNumSemanticClasses)));
}

int64_t TokenizerNetImpl::parameter_count() {
  int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

// ---------------------------------------------------------------------------------------------
// Loss.

namespace {
// Discrete gradient of the Jaccard loss along each row's sorted order (Berman et al., Alg. 1).
torch::Tensor lovasz_grad(const torch::Tensor& fg_sorted) {  // (R, N) -> (R, N)
  auto gts = fg_sorted.sum(1, true);
  auto intersection = gts - fg_sorted.cumsum(1);
  auto union_ = gts + (1 - fg_sorted).cumsum(1);
  auto jaccard = 1 - intersection / union_;
  if (jaccard.size(1) > 1)
    jaccard = torch::cat({jaccard.slice(1, 0, 1), jaccard.slice(1, 1) - jaccard.slice(1, 0, -1)}, 1);
  return jaccard;
}

// Each row's indices by descending error (ties in index order), rows sorted in parallel.
torch::Tensor descending_rows(const torch::Tensor& errors) {  // (R, N) float -> (R, N) int64
  auto e = errors.detach().to(torch::kFloat).contiguous();
  const int64_t R = e.size(0), N = e.size(1);
  auto order = torch::empty({R, N}, torch::kLong);
  const float* src = e.data_ptr<float>();
  int64_t* dst = order.data_ptr<int64_t>();
  std::atomic<bool> all_sortable{true};
  at::parallel_for(0, R, 1, [&](int64_t r0, int64_t r1) {
    for (int64_t r = r0; r < r1; ++r)
      if (!descending_order(src + r * N, N, dst + r * N)) all_sortable = false;
  });
  if (!all_sortable) return std::get<1>(e.sort(/*stable=*/true, 1, /*descending=*/true));  // NaN from a diverged step
  return order;
}
}  // namespace

torch::Tensor lovasz_binary(const torch::Tensor& p1, const torch::Tensor& labels) {
  // With two classes the errors of both classes are the same |y - p1|: sort once.
  auto fg = (labels == 1).to(torch::kFloat);                   // (N)
  auto errors = (fg - p1).abs();                               // (N)
  auto order = descending_rows(errors.unsqueeze(0)).squeeze(0);
  auto sorted = errors.index_select(0, order);
  auto fg_sorted = fg.index_select(0, order).unsqueeze(0);     // (1, N)
  const double n_fg = fg.sum().item<double>();
  std::vector<torch::Tensor> losses;
  if (n_fg < double(fg.size(0))) losses.push_back(torch::dot(sorted, lovasz_grad(1 - fg_sorted).squeeze(0)));
  if (n_fg > 0) losses.push_back(torch::dot(sorted, lovasz_grad(fg_sorted).squeeze(0)));
  if (losses.empty()) return p1.sum() * 0;
  return torch::stack(losses).mean();
}

torch::Tensor lovasz_softmax(const torch::Tensor& probs, const torch::Tensor& labels) {
  const int64_t C = probs.size(1);
  if (C == 2) return lovasz_binary(probs.select(1, 1), labels);
  auto present = (torch::bincount(labels, {}, C) > 0).nonzero().squeeze(1);  // (Cp) present classes
  if (present.size(0) == 0) return probs.sum() * 0;
  auto fg = (labels.unsqueeze(0) == present.unsqueeze(1)).to(torch::kFloat);  // (Cp, N)
  auto errors = (fg - probs.index_select(1, present).t()).abs();               // (Cp, N)
  auto order = descending_rows(errors);
  auto grad = lovasz_grad(fg.gather(1, order));                                // (Cp, N)
  return (errors.gather(1, order) * grad).sum(1).mean();
}

ForwardOut forward_net(TokenizerNet& net, const VoxelBatch& batch) {
  ForwardOut out;
  out.z = net->encoder(batch);                     // (B, c, h, w)
  out.q = net->quantizer(out.z);
  out.voxel_features = net->decoder(out.q.z_q);    // (B, Z, Cv, X, Y)
  out.geo_logits = voxel_logits(net, out.voxel_features);  // (V, 2)
  return out;
}

LossTerms tokenizer_loss(TokenizerNet& net, const VoxelBatch& batch, const ForwardOut& out) {
  const TokenizerConfig& c = net->config;
  auto labels = batch.labels.reshape(-1).to(torch::kLong);  // (V)
  auto occupied = labels != int64_t(kFree);
  auto geo_target = occupied.to(torch::kLong);
  LossTerms t;
  // Two-class softmax and cross-entropy through the logit margin: the same functions, without
  // softmax kernels over 640 k rows of two (they cost ~125 ms of a step).
  auto margin = out.geo_logits.select(1, 1) - out.geo_logits.select(1, 0);  // (V)
  if (c.geo_class_weights.empty()) {
    t.ce_geo = F::binary_cross_entropy_with_logits(margin, occupied.to(torch::kFloat));
  } else {
    std::vector<float> table(c.geo_class_weights);
    table.push_back(1.f);  // free
    auto voxel_weight = torch::tensor(table).index_select(0, labels);  // (V)
    t.ce_geo = F::binary_cross_entropy_with_logits(
        margin, occupied.to(torch::kFloat), F::BinaryCrossEntropyWithLogitsFuncOptions().weight(voxel_weight));
  }
  t.lovasz_geo = lovasz_binary(torch::sigmoid(margin), geo_target);
  auto idx = occupied.nonzero().squeeze(1);  // (N) ground-truth occupied voxels only
  if (idx.size(0) > 0) {
    auto feats = gather_voxel_features(out.voxel_features, idx);                                     // (N, Cv)
    auto logits = net->class_head->forward(feats).to(torch::kFloat);                                 // (N, 17)
    auto target = labels.index_select(0, idx);
    t.ce_sem = c.sem_class_weights.empty()
                   ? F::cross_entropy(logits, target)
                   : F::cross_entropy(logits, target, F::CrossEntropyFuncOptions().weight(torch::tensor(c.sem_class_weights)));
    t.lovasz_sem = lovasz_softmax(torch::softmax(logits, 1), target);
  } else {
    t.ce_sem = out.geo_logits.sum() * 0;
    t.lovasz_sem = t.ce_sem;
  }
  t.embed = out.q.embed_loss;
  t.total = c.w_ce_geo * t.ce_geo + c.w_lovasz_geo * t.lovasz_geo + c.w_ce_sem * t.ce_sem +
            c.w_lovasz_sem * t.lovasz_sem + c.w_embed * t.embed;
  return t;
}

std::vector<torch::Tensor> predict_labels_at(TokenizerNet& net, const torch::Tensor& voxel_features,
                                             const torch::Tensor& geo_logits, const std::vector<DecisionRule>& rules) {
  const int64_t B = voxel_features.size(0), Z = voxel_features.size(1), X = voxel_features.size(3),
                Y = voxel_features.size(4);
  if (rules.empty()) return {};
  const TokenizerConfig& c = net->config;
  // Occupied when the logit margin exceeds the rule's threshold (0: argmax, ties to free). The
  // class head runs once, on the voxels occupied under the lowest threshold; each correction of
  // the class prior is one argmax over those.
  float lowest = rules.front().occupied_margin;
  for (const DecisionRule& r : rules) lowest = std::min(lowest, r.occupied_margin);
  auto margin = geo_logits.select(1, 1) - geo_logits.select(1, 0);  // (V)
  auto idx = (margin > lowest).nonzero().squeeze(1);                // (N)
  torch::Tensor class_logits, idx_margin, log_prior;
  if (idx.size(0) > 0) {
    class_logits = net->class_head->forward(gather_voxel_features(voxel_features, idx)).to(torch::kFloat);  // (N, 17)
    idx_margin = margin.index_select(0, idx);
    if (!c.sem_class_weights.empty()) log_prior = torch::tensor(c.sem_class_weights).log();  // (17)
  }
  std::map<float, torch::Tensor> classes_by_correction;  // (N) uint8 each
  std::vector<torch::Tensor> out;
  for (const DecisionRule& r : rules) {
    auto labels = torch::full({B * X * Y * Z}, int64_t(kFree), torch::kUInt8);
    if (idx.size(0) > 0) {
      const float tau = log_prior.defined() ? r.class_prior_correction : 0.f;
      auto it = classes_by_correction.find(tau);
      if (it == classes_by_correction.end()) {
        auto scores = tau == 0.f ? class_logits : class_logits - tau * log_prior;
        it = classes_by_correction.emplace(tau, scores.argmax(1).to(torch::kUInt8)).first;
      }
      auto keep = idx_margin > r.occupied_margin;
      labels.index_put_({idx.index({keep})}, it->second.index({keep}));
    }
    out.push_back(labels.view({B, X, Y, Z}));
  }
  return out;
}

torch::Tensor predict_labels(TokenizerNet& net, const torch::Tensor& voxel_features, const torch::Tensor& geo_logits) {
  return predict_labels_at(net, voxel_features, geo_logits, {net->config.decision_rule()}).front();
}

torch::Tensor decode_tokens(TokenizerNet& net, const torch::Tensor& indices) {
  auto feats = net->decoder(net->quantizer->lookup(indices));  // (B, Z, Cv, X, Y)
  return predict_labels(net, feats, voxel_logits(net, feats));
}

// ---------------------------------------------------------------------------------------------
// State IO.

TensorData tensor_to_data(const torch::Tensor& t_in, DType float_dtype) {
  torch::Tensor t = t_in.detach().contiguous();
  TensorData d;
  if (t.is_floating_point()) {
    d.dtype = float_dtype;
    switch (float_dtype) {
      case DType::F32: t = t.to(torch::kFloat); break;
      case DType::F16: t = t.to(torch::kHalf); break;
      case DType::BF16: t = t.to(torch::kBFloat16); break;
      case DType::F64: t = t.to(torch::kDouble); break;
      default: throw Error("safetensors", std::string("not a float dtype: ") + dtype_name(float_dtype));
    }
  } else if (t.scalar_type() == torch::kLong) {
    d.dtype = DType::I64;
  } else if (t.scalar_type() == torch::kInt) {
    d.dtype = DType::I32;
  } else if (t.scalar_type() == torch::kShort) {
    d.dtype = DType::I16;
  } else if (t.scalar_type() == torch::kByte) {
    d.dtype = DType::U8;
  } else {
    throw Error("safetensors", std::string("unsupported tensor type ") + std::string(c10::toString(t.scalar_type())));
  }
  t = t.contiguous();
  for (int64_t s : t.sizes()) d.shape.push_back(s);
  d.bytes.resize(size_t(t.numel()) * t.element_size());
  if (!d.bytes.empty()) std::memcpy(d.bytes.data(), t.data_ptr(), d.bytes.size());
  return d;
}

torch::Tensor data_to_tensor(const TensorData& d) {
  c10::ScalarType st = torch::kFloat;
  switch (d.dtype) {
    case DType::F32: st = torch::kFloat; break;
    case DType::F16: st = torch::kHalf; break;
    case DType::BF16: st = torch::kBFloat16; break;
    case DType::F64: st = torch::kDouble; break;
    case DType::I64: st = torch::kLong; break;
    case DType::I32: st = torch::kInt; break;
    case DType::I16: st = torch::kShort; break;
    case DType::U8: st = torch::kByte; break;
  }
  auto t = torch::empty(d.shape, st);
  if (!d.bytes.empty()) std::memcpy(t.data_ptr(), d.bytes.data(), d.bytes.size());
  if (t.is_floating_point() && st != torch::kFloat && st != torch::kDouble) t = t.to(torch::kFloat);
  return t;
}

SafeTensors module_to_safetensors(torch::nn::Module& module, DType float_dtype) {
  SafeTensors st;
  for (const auto& p : module.named_parameters(true)) st.tensors[p.key()] = tensor_to_data(p.value(), float_dtype);
  for (const auto& b : module.named_buffers(true)) st.tensors[b.key()] = tensor_to_data(b.value(), float_dtype);
  return st;
}

void load_module_state(torch::nn::Module& module, const SafeTensors& st, const std::string& where) {
  torch::NoGradGuard no_grad;
  size_t matched = 0;
  auto load = [&](const std::string& name, torch::Tensor& dst) {
    auto it = st.tensors.find(name);
    if (it == st.tensors.end()) throw Error(where, "missing tensor " + name);
    auto src = data_to_tensor(it->second);
    if (src.sizes() != dst.sizes())
      throw Error(where, "tensor " + name + " has shape " + c10::str(src.sizes()) + ", the model needs " +
                             c10::str(dst.sizes()));
    dst.copy_(src.to(dst.scalar_type()));
    ++matched;
  };
  for (auto& p : module.named_parameters(true)) load(p.key(), p.value());
  for (auto& b : module.named_buffers(true)) load(b.key(), b.value());
  if (matched != st.tensors.size()) {
    std::string extra;
    auto params = module.named_parameters(true);
    auto buffers = module.named_buffers(true);
    for (const auto& [name, t] : st.tensors)
      if (!params.contains(name) && !buffers.contains(name)) extra = name;
    throw Error(where, "unexpected tensor " + extra + " (the file does not match this model)");
  }
}

SafeTensors tokenizer_weights(TokenizerNet& net, DType float_dtype, const std::map<std::string, std::string>& extra) {
  SafeTensors st = module_to_safetensors(*net, float_dtype);
  st.metadata = extra;
  st.metadata["format"] = kWeightsFormat;
  st.metadata["format_version"] = std::to_string(kWeightsFormatVersion);
  st.metadata["config"] = net->config.to_json();
  return st;
}

TokenizerNet load_tokenizer_weights(const SafeTensors& st, const std::string& where) {
  auto get = [&](const char* key) {
    auto it = st.metadata.find(key);
    if (it == st.metadata.end())
      throw Error(where, std::string("not a tokenizer weight file: __metadata__ has no \"") + key + "\"");
    return it->second;
  };
  if (get("format") != kWeightsFormat)
    throw Error(where, "__metadata__ format is \"" + get("format") + "\", expected \"" + kWeightsFormat + "\"");
  if (get("format_version") != std::to_string(kWeightsFormatVersion))
    throw Error(where, "format_version " + get("format_version") + " is not supported (this build reads " +
                           std::to_string(kWeightsFormatVersion) + ")");
  TokenizerConfig config = TokenizerConfig::from_json(get("config"), where + " (__metadata__ config)");
  TokenizerNet net(config);
  load_module_state(*net, st, where);
  return net;
}

namespace {
// scatter_reduce (the pillar max-pool) warns on first use that its API is beta, through glog
// with a "Logging before InitGoogleLogging" banner: noise for users. Other warnings pass on.
class QuietBetaWarnings : public c10::WarningHandler {
 public:
  explicit QuietBetaWarnings(c10::WarningHandler* next) : next_(next) {}
  void process(const c10::SourceLocation& where, const std::string& msg, const bool verbatim) override {
    if (msg.find("is in beta and the API may change") != std::string::npos) return;
    next_->process(where, msg, verbatim);
  }

 private:
  c10::WarningHandler* next_;
};
}  // namespace

void configure_torch_threads() {
  static QuietBetaWarnings quiet(c10::Warning::get_warning_handler());
  c10::Warning::set_warning_handler(&quiet);  // per thread in c10: set on every caller's thread
  static std::once_flag once;
  std::call_once(once, [] {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    torch::set_num_threads(int(cores));
  });
}

}  // namespace occ::model
