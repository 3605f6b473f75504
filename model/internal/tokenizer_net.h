// The scene tokenizer network in libtorch (private to model/: torch types never leave it).
// Shapes: B batch, X x Y x Z the voxel grid (200 x 200 x 16), h x w the token grid
// (X / r x Y / r), c latent channels, K codes, P non-free voxels in the batch.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <torch/nn.h>

#include "model/safetensors.h"
#include "model/tokenizer_config.h"
#include "scenes/grid.h"

namespace occ::model {

// A batch of grids: the non-free voxels as pseudo points (the encoder never sees free voxels)
// and, for the loss and metrics, the dense labels.
struct VoxelBatch {
  int64_t batch = 0;
  torch::Tensor point_pillar;  // (P) int64, b * X * Y + x * Y + y
  torch::Tensor point_height;  // (P) int64, z
  torch::Tensor point_label;   // (P) int64, 0..16
  torch::Tensor labels;        // (B, X, Y, Z) uint8, 0..17 (17 = free)
};
VoxelBatch make_voxel_batch(const std::vector<const OccupancyGrid*>& grids, const TokenizerConfig& config);

// PointPillars-style embedding: per point (height embedding, label embedding) -> shared MLP ->
// max over the points of each pillar (scatter-max), giving a BEV map; empty pillars are zero.
struct PillarEncoderImpl : torch::nn::Module {
  explicit PillarEncoderImpl(const TokenizerConfig& config);
  torch::Tensor forward(const VoxelBatch& batch);  // -> (B, C0, X, Y)
  int grid_x, grid_y, channels;
  torch::nn::Embedding height_embed{nullptr}, label_embed{nullptr};
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
};
TORCH_MODULE(PillarEncoder);

// Pre-activation residual block: x + conv(silu(norm(conv(silu(norm(x)))))).
struct ResBlockImpl : torch::nn::Module {
  explicit ResBlockImpl(int channels);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::GroupNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
};
TORCH_MODULE(ResBlock);

// Multi-head self-attention inside w x w windows with a learned relative position bias
// ((2w - 1)^2 x heads table) and an optional additive mask for shifted windows.
struct WindowAttentionImpl : torch::nn::Module {
  WindowAttentionImpl(int channels, int heads, int window);
  // x: (B * nW, w * w, C); mask: (nW, w * w, w * w) additive or undefined.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);
  int channels, heads, window;
  torch::nn::Linear qkv{nullptr}, proj{nullptr};
  torch::Tensor bias_table;  // ((2w - 1)^2, heads)
  torch::Tensor bias_index;  // (w * w, w * w) int64 into bias_table
};
TORCH_MODULE(WindowAttention);

// Swin transformer block on a (B, C, h, w) map: LN -> (shifted) window attention -> residual ->
// LN -> MLP -> residual. Shifted blocks roll by window / 2 and mask attention across the seams.
struct SwinBlockImpl : torch::nn::Module {
  SwinBlockImpl(int channels, int heads, int window, int shift, float mlp_ratio, int h, int w);
  torch::Tensor forward(const torch::Tensor& x);
  int window, shift;
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  WindowAttention attn{nullptr};
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  torch::Tensor mask;  // (nW, w * w, w * w) or undefined when shift == 0
};
TORCH_MODULE(SwinBlock);

struct EncoderImpl : torch::nn::Module {
  explicit EncoderImpl(const TokenizerConfig& config);
  torch::Tensor forward(const VoxelBatch& batch);  // -> z (B, c, h, w)
  PillarEncoder pillars{nullptr};
  torch::nn::Sequential down{nullptr};
  torch::nn::Conv2d to_latent{nullptr};
  torch::nn::ModuleList swin{nullptr};
};
TORCH_MODULE(Encoder);

struct Quantized {
  torch::Tensor z_q;         // (B, c, h, w) straight-through: forward = codes, gradient -> z
  torch::Tensor indices;     // (B, h, w) int64
  torch::Tensor embed_loss;  // codebook + beta * commitment
  torch::Tensor perplexity;  // exp(entropy of the batch's code histogram)
};

// K x c codebook, L2 nearest neighbour, straight-through estimator, codebook/commitment loss.
// `usage` is an EMA of how often each code is picked per step; dead codes are revived from
// encoder outputs of the current batch.
struct VectorQuantizerImpl : torch::nn::Module {
  VectorQuantizerImpl(int codes, int channels, float commitment);
  Quantized forward(const torch::Tensor& z);
  torch::Tensor lookup(const torch::Tensor& indices);  // (B, h, w) -> (B, c, h, w)
  // Replaces codes with usage < threshold by distinct random rows of z_flat; returns how many.
  int revive(const torch::Tensor& z_flat, float threshold, std::mt19937_64& rng);
  // Sets every code to a distinct random row of z_flat (data-dependent init at step 0).
  void init_from(const torch::Tensor& z_flat, std::mt19937_64& rng);
  void update_usage(const torch::Tensor& indices);
  int codes, channels;
  float commitment;
  torch::Tensor codebook;     // (K, c) parameter
  torch::Tensor usage;        // (K) buffer
  torch::Tensor initialised;  // () buffer, 0 until init_from ran
};
TORCH_MODULE(VectorQuantizer);

// Conv blocks + x2 up-sampling back to X x Y, then height restored by a 1x1 conv to Z * Cv
// channels: every voxel gets a Cv-dim feature. The features stay channel-first, as the convs
// leave them: the voxel head runs there as one batched product, and only the voxels a head
// needs are gathered (a permute to (B, X, Y, Z, Cv) would copy 5 M floats each way).
struct DecoderImpl : torch::nn::Module {
  explicit DecoderImpl(const TokenizerConfig& config);
  torch::Tensor forward(const torch::Tensor& z_q);  // -> (B, Z, Cv, X, Y)
  int grid_z, voxel_channels;
  torch::nn::Conv2d from_latent{nullptr};
  ResBlock latent_block{nullptr};
  torch::nn::Sequential up{nullptr};
  torch::nn::Conv2d to_voxels{nullptr};
};
TORCH_MODULE(Decoder);

struct TokenizerNetImpl : torch::nn::Module {
  explicit TokenizerNetImpl(const TokenizerConfig& config);
  TokenizerConfig config;
  Encoder encoder{nullptr};
  VectorQuantizer quantizer{nullptr};
  Decoder decoder{nullptr};
  torch::nn::Linear voxel_head{nullptr};       // Cv -> 2 (free, occupied)
  torch::nn::Sequential class_head{nullptr};   // Cv -> hidden -> 17, only on occupied voxels
  int64_t parameter_count();
};
TORCH_MODULE(TokenizerNet);

// Lovasz-softmax (Berman et al. 2018) from its definition: for each class c present in
// `labels`, errors e_i = |[y_i = c] - p_i(c)| sorted descending, dotted with the discrete
// gradient of the Jaccard loss 1 - |G ∩ top-k| / |G ∪ top-k| along the sorted order; mean over
// the present classes. probs (N, C) rows summing to 1, labels (N) int64.
torch::Tensor lovasz_softmax(const torch::Tensor& probs, const torch::Tensor& labels);
// The two-class case from p1 = p(class 1) (N) alone.
torch::Tensor lovasz_binary(const torch::Tensor& p1, const torch::Tensor& labels);

struct LossTerms {
  torch::Tensor total, ce_geo, lovasz_geo, ce_sem, lovasz_sem, embed;
};
struct ForwardOut {
  torch::Tensor z;  // (B, c, h, w) encoder output before quantisation
  Quantized q;
  torch::Tensor voxel_features;  // (B, Z, Cv, X, Y), the decoder's layout
  torch::Tensor geo_logits;      // (B * X * Y * Z, 2), voxels in label order (b, x, y, z)
};
// The voxel head over channel-first features (B, Z, Cv, X, Y) -> (B * X * Y * Z, 2).
torch::Tensor voxel_logits(TokenizerNet& net, const torch::Tensor& voxel_features);
// The features of the voxels `index` (N) int64 in label order (b, x, y, z) -> (N, Cv).
torch::Tensor gather_voxel_features(const torch::Tensor& voxel_features, const torch::Tensor& index);
ForwardOut forward_net(TokenizerNet& net, const VoxelBatch& batch);
// The class head is evaluated on (and so supervised by) ground-truth occupied voxels only.
LossTerms tokenizer_loss(TokenizerNet& net, const VoxelBatch& batch, const ForwardOut& out);
// Labels (B, X, Y, Z) uint8 under the config's decision rule: free where the voxel head says
// free, else the class head's (prior-corrected) argmax; the class head runs only on those voxels.
torch::Tensor predict_labels(TokenizerNet& net, const torch::Tensor& voxel_features, const torch::Tensor& geo_logits);
// The same under several decision rules, from one pass of the class head.
std::vector<torch::Tensor> predict_labels_at(TokenizerNet& net, const torch::Tensor& voxel_features,
                                             const torch::Tensor& geo_logits, const std::vector<DecisionRule>& rules);
torch::Tensor decode_tokens(TokenizerNet& net, const torch::Tensor& indices);  // (B, h, w) -> labels

// Module state <-> safetensors: every parameter and buffer by its dotted name.
SafeTensors module_to_safetensors(torch::nn::Module& module, DType float_dtype);
// Strict: missing, unexpected or mis-shaped entries are errors naming `where`.
void load_module_state(torch::nn::Module& module, const SafeTensors& st, const std::string& where);
TensorData tensor_to_data(const torch::Tensor& t, DType float_dtype);
torch::Tensor data_to_tensor(const TensorData& d);  // float types -> fp32, ints -> int64/int32

// Weight files: parameters and buffers plus __metadata__ {format, format_version, config (JSON),
// and whatever `extra` adds (step, validation scores, ...)}.
constexpr const char* kWeightsFormat = "occllama-scene-tokenizer";
constexpr int kWeightsFormatVersion = 1;
SafeTensors tokenizer_weights(TokenizerNet& net, DType float_dtype, const std::map<std::string, std::string>& extra);
// Checks format and version, builds the network from the stored config and loads it strictly.
TokenizerNet load_tokenizer_weights(const SafeTensors& st, const std::string& where);

// Sets intra-op threads to the core count once (cpuinfo sees one core here).
void configure_torch_threads();

}  // namespace occ::model
