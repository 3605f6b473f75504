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
void write_safetensors(const std::filesystem::path& path, const SafeTensors& st);  // atomic

}  // namespace occ::model
