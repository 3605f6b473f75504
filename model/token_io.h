// Token grids on disk: one frame as a numpy .npy (H/r x W/r, int16 when the codebook fits, else
// int32), and a dataset-wide token cache for the world model: <dir>/tokens.npy (N x H/r x W/r)
// plus <dir>/tokens.json naming each row's scene and sample token and the tokenizer used.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "model/tokenizer.h"

namespace occ::model {

void write_token_npy(const std::filesystem::path& path, const TokenGrid& tokens, int codebook_size);  // atomic
// Accepts int16/int32/int64 2-D arrays; errors name the file.
TokenGrid read_token_npy(const std::filesystem::path& path);
// The same from a .npy image in memory; `where` names it in errors.
TokenGrid parse_token_npy(const void* bytes, size_t size, const std::string& where);
// Largest token grid side read (the paper's is 50, the default tokenizer's 25).
constexpr int kMaxTokenGridSide = 4096;

struct TokenCache {
  int height = 0, width = 0, codebook_size = 0;
  std::string tokenizer;  // weights file it was made with
  std::string tokenizer_step;
  std::vector<std::string> scenes, samples;  // row i: scene name and sample token
  std::vector<int32_t> codes;                // rows x height x width

  size_t rows() const { return scenes.size(); }
  TokenGrid row(size_t i) const;
  // Row of (scene, sample), or -1.
  long find(const std::string& scene, const std::string& sample) const;
};

constexpr const char* kTokenCacheIndex = "tokens.json";
constexpr const char* kTokenCacheArray = "tokens.npy";
void write_token_cache(const std::filesystem::path& dir, const TokenCache& cache);  // both files atomic
TokenCache read_token_cache(const std::filesystem::path& dir);
// The same from the index's text and the array's .npy image; the names are used in errors.
TokenCache parse_token_cache(std::string_view index_text, const std::string& index_where,
                             const void* array_bytes, size_t array_size,
                             const std::string& array_where);

}  // namespace occ::model
