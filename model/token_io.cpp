#include "model/token_io.h"

#include <cstring>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/json_limits.h"
#include "scenes/npy.h"

namespace occ::model {
namespace {

NpyArray codes_array(std::vector<size_t> shape, const std::vector<int32_t>& codes, int codebook_size) {
  NpyArray a;
  a.shape = std::move(shape);
  if (codebook_size <= 32768) {
    a.descr = "<i2";
    a.data.resize(codes.size() * 2);
    for (size_t i = 0; i < codes.size(); ++i) {
      const int16_t v = int16_t(codes[i]);
      std::memcpy(a.data.data() + 2 * i, &v, 2);
    }
  } else {
    a.descr = "<i4";
    a.data.resize(codes.size() * 4);
    if (!codes.empty()) std::memcpy(a.data.data(), codes.data(), a.data.size());
  }
  return a;
}

std::vector<int32_t> array_codes(const NpyArray& a, const std::string& where) {
  if (a.fortran_order) throw Error(where, "token arrays must be C-ordered");
  const size_t n = a.element_count();
  std::vector<int32_t> out(n);
  if (a.descr == "<i2") {
    for (size_t i = 0; i < n; ++i) {
      int16_t v;
      std::memcpy(&v, a.data.data() + 2 * i, 2);
      out[i] = v;
    }
  } else if (a.descr == "<i4") {
    if (n) std::memcpy(out.data(), a.data.data(), 4 * n);
  } else if (a.descr == "<i8") {
    for (size_t i = 0; i < n; ++i) {
      int64_t v;
      std::memcpy(&v, a.data.data() + 8 * i, 8);
      out[i] = int32_t(v);
    }
  } else {
    throw Error(where, "token array has dtype " + a.descr + ", expected <i2, <i4 or <i8");
  }
  for (int32_t v : out)
    if (v < 0) throw Error(where, "negative token " + std::to_string(v));
  return out;
}

}  // namespace

void write_token_npy(const std::filesystem::path& path, const TokenGrid& t, int codebook_size) {
  write_npy(path, codes_array({size_t(t.height), size_t(t.width)}, t.codes, codebook_size));
}

TokenGrid read_token_npy(const std::filesystem::path& path) {
  const std::string bytes = read_file(path, kMaxArrayBytes, "arrays (.npy and .npz)");
  return parse_token_npy(bytes.data(), bytes.size(), path.string());
}

TokenGrid parse_token_npy(const void* bytes, size_t size, const std::string& where) {
  const NpyArray a = parse_npy(bytes, size, where);
  if (a.shape.size() != 2) throw Error(where, "a token grid must be 2-D (H/r x W/r)");
  if (a.shape[0] > size_t(kMaxTokenGridSide) || a.shape[1] > size_t(kMaxTokenGridSide))
    throw Error(where, "token grid is over the limit of " + std::to_string(kMaxTokenGridSide) +
                           " tokens per side");
  TokenGrid t;
  t.height = int(a.shape[0]);
  t.width = int(a.shape[1]);
  t.codes = array_codes(a, where);
  return t;
}

TokenGrid TokenCache::row(size_t i) const {
  TokenGrid t;
  t.height = height;
  t.width = width;
  const size_t n = size_t(height) * size_t(width);
  t.codes.assign(codes.begin() + long(i * n), codes.begin() + long((i + 1) * n));
  return t;
}

long TokenCache::find(const std::string& scene, const std::string& sample) const {
  for (size_t i = 0; i < scenes.size(); ++i)
    if (scenes[i] == scene && samples[i] == sample) return long(i);
  return -1;
}

void write_token_cache(const std::filesystem::path& dir, const TokenCache& c) {
  if (c.codes.size() != c.rows() * size_t(c.height) * size_t(c.width) || c.samples.size() != c.scenes.size())
    throw Error(dir.string(), "token cache sizes disagree");
  nlohmann::json j;
  j["format"] = "occllama-token-cache";
  j["format_version"] = 1;
  j["height"] = c.height;
  j["width"] = c.width;
  j["codebook_size"] = c.codebook_size;
  j["tokenizer"] = c.tokenizer;
  j["tokenizer_step"] = c.tokenizer_step;
  nlohmann::json frames = nlohmann::json::array();
  for (size_t i = 0; i < c.rows(); ++i) frames.push_back({{"scene", c.scenes[i]}, {"sample", c.samples[i]}});
  j["frames"] = frames;
  write_npy(dir / kTokenCacheArray, codes_array({c.rows(), size_t(c.height), size_t(c.width)}, c.codes, c.codebook_size));
  write_text_atomic(dir / kTokenCacheIndex, j.dump(1) + "\n");
}

TokenCache read_token_cache(const std::filesystem::path& dir) {
  const std::filesystem::path index = dir / kTokenCacheIndex, array = dir / kTokenCacheArray;
  const std::string text = read_json_file(index);
  const std::string bytes = read_file(array, kMaxArrayBytes, "arrays (.npy and .npz)");
  return parse_token_cache(text, index.string(), bytes.data(), bytes.size(), array.string());
}

namespace {

// A positive integer no larger than `limit`; get<int>() of a float such as 1e20 is undefined
// behaviour, so the type is checked first.
int positive_int(const nlohmann::json& j, const char* key, int64_t limit, const std::string& where) {
  const nlohmann::json& v = j.at(key);
  if (!v.is_number_integer() || v.get<int64_t>() <= 0 || v.get<int64_t>() > limit)
    throw Error(where, std::string("\"") + key + "\" must be an integer in 1.." +
                           std::to_string(limit) + ", found " + v.dump());
  return int(v.get<int64_t>());
}

}  // namespace

TokenCache parse_token_cache(std::string_view index_text, const std::string& index_where,
                             const void* array_bytes, size_t array_size,
                             const std::string& array_where) {
  check_json_limits(index_text, index_where);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(index_text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(index_where, std::string("not valid JSON: ") + e.what());
  }
  TokenCache c;
  try {
    if (j.at("format").get<std::string>() != "occllama-token-cache")
      throw Error(index_where, "not a token cache index");
    c.height = positive_int(j, "height", kMaxTokenGridSide, index_where);
    c.width = positive_int(j, "width", kMaxTokenGridSide, index_where);
    c.codebook_size = positive_int(j, "codebook_size", INT32_MAX, index_where);
    c.tokenizer = j.value("tokenizer", "");
    c.tokenizer_step = j.value("tokenizer_step", "");
    for (const auto& f : j.at("frames")) {
      c.scenes.push_back(f.at("scene").get<std::string>());
      c.samples.push_back(f.at("sample").get<std::string>());
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(index_where, std::string("malformed token cache index: ") + e.what());
  }
  const NpyArray a = parse_npy(array_bytes, array_size, array_where);
  if (a.shape.size() != 3 || a.shape[0] != c.rows() || a.shape[1] != size_t(c.height) ||
      a.shape[2] != size_t(c.width))
    throw Error(array_where, "shape does not match " + index_where);
  c.codes = array_codes(a, array_where);
  for (int32_t v : c.codes)
    if (v >= c.codebook_size)
      throw Error(array_where, "token " + std::to_string(v) + " is outside the codebook");
  return c;
}

}  // namespace occ::model
