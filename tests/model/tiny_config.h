// A tokenizer small enough to train in tests: 32 x 32 x 16 grids, 8 x 8 tokens.
#pragma once

#include <filesystem>
#include <string>

#include "model/tokenizer_config.h"
#include "scenes/atomic_file.h"
#include "scenes/grid.h"

namespace occ::model::testing {

inline std::string tiny_config_json(int grid = 32) {
  return R"({"name": "tiny", "grid_x": )" + std::to_string(grid) + R"(, "grid_y": )" + std::to_string(grid) +
         R"(, "grid_z": 16,
    "height_embed": 8, "label_embed": 8, "point_hidden": 32, "encoder_channels": [32, 48, 64], "downsample": 4,
    "swin_blocks": 2, "swin_heads": 2, "swin_window": 4, "swin_mlp_ratio": 2.0,
    "latent_channels": 32, "codebook_size": 64, "revive_every": 2, "revive_threshold": 0.01,
    "decoder_channels": [64, 48], "voxel_channels": 8, "class_hidden": 32})";
}

inline TokenizerConfig tiny_config(int grid = 32) { return TokenizerConfig::from_json(tiny_config_json(grid), "tiny"); }

// A grid x grid crop of a full Occ3D frame around the ego (the grid's centre).
inline OccupancyGrid centre_crop(const OccupancyGrid& full, int size, int offset_x = 0, int offset_y = 0) {
  GridSpec spec = full.spec;
  spec.nx = spec.ny = size;
  const int x0 = (full.spec.nx - size) / 2 + offset_x, y0 = (full.spec.ny - size) / 2 + offset_y;
  spec.origin = full.spec.origin + full.spec.voxel_size * Eigen::Vector3f(float(x0), float(y0), 0.f);
  OccupancyGrid g = OccupancyGrid::empty(spec);
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j)
      for (int k = 0; k < spec.nz; ++k) g.at(i, j, k) = full.at(x0 + i, y0 + j, k);
  return g;
}

inline std::filesystem::path real_sample() {
  return std::filesystem::path(OCC_SHARED_DIR) / "data" / "occ3d_sample" / "labels.npz";
}

}  // namespace occ::model::testing
