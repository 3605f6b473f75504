// The scene tokenizer's hyper-parameters, read from a JSON file (model/configs/<name>.json).
// Plain C++ so that the CLI and other libraries can inspect a config without torch.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace occ::model {

// How the heads' logits become labels at inference (both tuned after training on held-out scenes).
struct DecisionRule {
  float occupied_margin = 0;         // occupied when logit(occupied) - logit(free) exceeds this
  float class_prior_correction = 0;  // see TokenizerConfig::class_prior_correction
};

// Largest grid axis, layer width, head or block count a config may ask for.
constexpr int kMaxTokenizerSize = 16384;

struct TokenizerConfig {
  std::string name = "default";

  // Input grid (Occ3D: 200 x 200 x 16, labels 0..17 with 17 = free).
  int grid_x = 200, grid_y = 200, grid_z = 16;

  // Encoder: per-point height and label embeddings -> shared MLP -> max-pool per pillar.
  int height_embed = 8;
  int label_embed = 8;
  int point_hidden = 32;
  // BEV channels at full resolution (pillar features) and after each stride-2 stage:
  // log2(downsample) + 1 entries.
  std::vector<int> encoder_channels{32, 64, 96, 128};
  int downsample = 8;  // r: tokens are (grid_x / r) x (grid_y / r)

  // Swin blocks at token resolution; blocks alternate regular and shifted windows.
  int swin_blocks = 2;
  int swin_heads = 4;
  int swin_window = 5;
  float swin_mlp_ratio = 2.0f;

  // Vector quantiser: K codes of dimension c.
  int latent_channels = 128;  // c
  int codebook_size = 512;    // K
  float commitment = 0.25f;   // beta of the commitment term inside the embedding loss
  int revive_every = 50;      // steps between dead-code revivals (0 = never)
  float revive_threshold = 0.01f;  // dead: used in fewer than this fraction of recent steps (EMA)

  // Decoder: channels at token resolution and after each x2 up-sampling up to half resolution:
  // log2(r) entries; the last x2 is a pixel shuffle straight to per-voxel features.
  std::vector<int> decoder_channels{128, 96, 64};
  int voxel_channels = 8;   // per-voxel feature size once height is restored
  int class_hidden = 32;    // hidden width of the class head MLP

  // Loss weights (the paper's): 10 CE(geo) + 5 Lovasz(geo) + 10 CE(sem) + 5 Lovasz(sem) + 5 emb.
  float w_ce_geo = 10, w_lovasz_geo = 5, w_ce_sem = 10, w_lovasz_sem = 5, w_embed = 5;
  // Per-class weights, indexed by the 17 semantic labels (empty = all 1). sem_class_weights weight
  // the semantic CE (a weighted mean); geo_class_weights weight the geometry CE of voxels that are
  // occupied in the ground truth by their class (free voxels keep weight 1), so that the decoder
  // is pushed to restore the small objects that fall between codes.
  std::vector<float> sem_class_weights, geo_class_weights;

  // Decision threshold of the voxel head: a voxel is occupied when logit(occupied) - logit(free)
  // exceeds this. 0 is the argmax; it is tuned after training on held-out scenes, since the loss
  // does not fix the trade between missed and invented voxels.
  float occupied_margin = 0;
  // Class scores at inference are logit_c - class_prior_correction * ln(sem_class_weights[c]):
  // weighted CE trains the class head towards p(c) * w_c, so 1 undoes that prior shift (logit
  // adjustment), 0 keeps it; in between is tuned like the margin. No effect without weights.
  float class_prior_correction = 0;

  DecisionRule decision_rule() const { return {occupied_margin, class_prior_correction}; }

  // Copies the keys that do not change the network (w_*, the class weights, the decision rule)
  // of `other`; the architecture stays.
  void take_tunable_keys(const TokenizerConfig& other);
  // Empty when the two configs build the same network, else the first architecture key that differs.
  std::string architecture_difference(const TokenizerConfig& other) const;

  int tokens_x() const { return grid_x / downsample; }
  int tokens_y() const { return grid_y / downsample; }
  int stages() const;  // log2(downsample)

  // Throws occ::Error(where, ...) naming the offending key for impossible sizes.
  void validate(const std::string& where) const;
  std::string to_json() const;  // every key, pretty-printed
  // Unknown keys and wrong types are errors; missing keys keep the defaults above.
  static TokenizerConfig from_json(const std::string& text, const std::string& where);
};

// Folder of the shipped configs and weights (model/ in the source tree).
std::filesystem::path model_data_dir();
// `name_or_path` is a JSON file path or the name of a shipped config ("default", "paper",
// "paper-qa").
TokenizerConfig load_tokenizer_config(const std::string& name_or_path);
// model/weights/tokenizer-default.safetensors
std::filesystem::path default_tokenizer_weights();

}  // namespace occ::model
