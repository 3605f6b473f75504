// The trained scene tokenizer for inference: occupancy grid -> token grid -> occupancy grid.
// Plain C++ types only (torch stays inside model/).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "model/tokenizer_config.h"
#include "scenes/grid.h"

namespace occ::model {

// Codebook indices of one scene, row-major over (x, y) like the grid: codes[i * width + j] is
// the token of BEV cell (i, j), covering voxels [i r, (i + 1) r) x [j r, (j + 1) r) x all z.
struct TokenGrid {
  int height = 0, width = 0;  // tokens along x and y (grid_x / r, grid_y / r)
  std::vector<int32_t> codes;

  int32_t at(int i, int j) const { return codes[size_t(i) * size_t(width) + size_t(j)]; }
};

class SceneTokenizer {
 public:
  // Loads fp32 or fp16 weights written by `occ train tokenizer`; the config comes from the file.
  // Errors name the file (not safetensors, wrong format/version, tensors missing or mis-shaped).
  static SceneTokenizer load(const std::filesystem::path& weights);
  ~SceneTokenizer();
  SceneTokenizer(SceneTokenizer&&) noexcept;
  SceneTokenizer& operator=(SceneTokenizer&&) noexcept;

  const TokenizerConfig& config() const;
  const std::map<std::string, std::string>& metadata() const;  // the file's __metadata__
  int64_t parameter_count() const;
  int codebook_size() const { return config().codebook_size; }
  // Overrides the file's decision rule (config occupied_margin, class_prior_correction), e.g. to
  // tune it; non-finite values are errors.
  void set_decision_rule(const DecisionRule& rule);

  std::vector<TokenGrid> encode(const std::vector<const OccupancyGrid*>& grids) const;
  TokenGrid encode(const OccupancyGrid& grid) const;
  // Token grids of the config's size with codes in [0, K); throws occ::Error otherwise.
  std::vector<OccupancyGrid> decode(const std::vector<const TokenGrid*>& tokens) const;
  OccupancyGrid decode(const TokenGrid& tokens) const;
  // decode(encode(grid)); the result has the input's spec and no masks.
  OccupancyGrid reconstruct(const OccupancyGrid& grid) const;

  // reconstruct() under each of several decision rules from one encode + decode: what tuning
  // them needs.
  std::vector<OccupancyGrid> reconstruct_under(const OccupancyGrid& grid, const std::vector<DecisionRule>& rules) const;
  // Writes the weights (fp16) with the current config, e.g. after set_decision_rule, and the
  // file's metadata plus `extra`; atomically.
  void save(const std::filesystem::path& path, const std::map<std::string, std::string>& extra = {}) const;

  // The codebook (K x c, row-major), e.g. to initialise a world model's scene embeddings.
  std::vector<float> codebook() const;

 private:
  struct Impl;
  explicit SceneTokenizer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace occ::model
