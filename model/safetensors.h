// safetensors files (FACTS.md section 8): an 8-byte little-endian header length N, N bytes of
// JSON {name: {dtype, shape, data_offsets: [begin, end)}, "__metadata__": {string: string}},
// then the tensor bytes (little-endian, row-major), offsets counted from byte 8 + N.
// Plain C++ (no torch) so any tool can read the tokenizer's weights.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace occ::model {

enum class DType { F32, F16, BF16, F64, I64, I32, I16, U8 };
size_t dtype_size(DType d);
const char* dtype_name(DType d);  // "F32", "F16", ...

struct TensorData {
  DType dtype = DType::F32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;  // element_count() * dtype_size(dtype) bytes, little-endian

  int64_t element_count() const;
};

struct SafeTensors {
  std::map<std::string, TensorData> tensors;
  std::map<std::string, std::string> metadata;  // the "__metadata__" object
};

// Serialises tensors sorted by name, header padded with spaces to a multiple of 8 bytes.
std::vector<uint8_t> serialize_safetensors(const SafeTensors& st);
// Validates everything: header length, JSON, dtypes, shapes vs offsets, overlapping or
// out-of-range offsets. `where` names the file in errors.
SafeTensors parse_safetensors(const uint8_t* data, size_t size, const std::string& where);

SafeTensors read_safetensors(const std::filesystem::path& path);

// A tensor inside a buffer that someone else owns (a MappedSafeTensors file).
struct TensorView {
  DType dtype = DType::F32;
  std::vector<int64_t> shape;
  const uint8_t* data = nullptr;  // element_count() * dtype_size(dtype) bytes, little-endian
  size_t size = 0;

  int64_t element_count() const;
};

// A safetensors file mapped read-only into memory: the tensors are views of the mapping, so a
// checkpoint of many GB is read straight from the page cache and never copied into a buffer of
// its own (a loader copies one tensor at a time into the network and releases its pages).
// Validated as parse_safetensors does; errors name the file.
class MappedSafeTensors {
 public:
  explicit MappedSafeTensors(const std::filesystem::path& path);
  ~MappedSafeTensors();
  MappedSafeTensors(MappedSafeTensors&& other) noexcept;
  MappedSafeTensors& operator=(MappedSafeTensors&& other) noexcept;
  MappedSafeTensors(const MappedSafeTensors&) = delete;
  MappedSafeTensors& operator=(const MappedSafeTensors&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const std::map<std::string, TensorView>& tensors() const { return tensors_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  // Hints that `t`'s pages are done with (madvise DONTNEED): resident memory stays near one
  // copy of the weights, the network's, while a large file streams through.
  void release(const TensorView& t) const;

 private:
  std::filesystem::path path_;
  void* map_ = nullptr;
  size_t map_size_ = 0;
  std::map<std::string, TensorView> tensors_;
  std::map<std::string, std::string> metadata_;
};
void write_safetensors(const std::filesystem::path& path, const SafeTensors& st);  // atomic

}  // namespace occ::model
