#include "model/safetensors.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/json_limits.h"

namespace occ::model {
namespace {

using json = nlohmann::json;

constexpr uint64_t kMaxHeader = 100u << 20;  // the format's own limit is 100 MB

bool parse_dtype(const std::string& s, DType& d) {
  static const std::pair<const char*, DType> names[] = {
      {"F32", DType::F32}, {"F16", DType::F16}, {"BF16", DType::BF16}, {"F64", DType::F64},
      {"I64", DType::I64}, {"I32", DType::I32}, {"I16", DType::I16},   {"U8", DType::U8}};
  for (const auto& [n, v] : names)
    if (s == n) {
      d = v;
      return true;
    }
  return false;
}

}  // namespace

size_t dtype_size(DType d) {
  switch (d) {
    case DType::F64:
    case DType::I64: return 8;
    case DType::F32:
    case DType::I32: return 4;
    case DType::F16:
    case DType::BF16:
    case DType::I16: return 2;
    case DType::U8: return 1;
  }
  return 0;
}

const char* dtype_name(DType d) {
  switch (d) {
    case DType::F32: return "F32";
    case DType::F16: return "F16";
    case DType::BF16: return "BF16";
    case DType::F64: return "F64";
    case DType::I64: return "I64";
    case DType::I32: return "I32";
    case DType::I16: return "I16";
    case DType::U8: return "U8";
  }
  return "?";
}

int64_t TensorData::element_count() const {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  return n;
}

std::vector<uint8_t> serialize_safetensors(const SafeTensors& st) {
  json header = json::object();
  if (!st.metadata.empty()) header["__metadata__"] = st.metadata;
  uint64_t offset = 0;
  for (const auto& [name, t] : st.tensors) {  // std::map: sorted by name
    if (name == "__metadata__") throw Error(name, "reserved tensor name");
    const uint64_t n = uint64_t(t.element_count()) * dtype_size(t.dtype);
    if (n != t.bytes.size())
      throw Error(name, "tensor holds " + std::to_string(t.bytes.size()) + " bytes, shape needs " +
                            std::to_string(n));
    header[name] = {{"dtype", dtype_name(t.dtype)}, {"shape", t.shape},
                    {"data_offsets", {offset, offset + n}}};
    offset += n;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  std::vector<uint8_t> out(8 + text.size() + offset);
  const uint64_t len = text.size();
  for (int i = 0; i < 8; ++i) out[i] = uint8_t(len >> (8 * i));
  std::memcpy(out.data() + 8, text.data(), text.size());
  uint8_t* body = out.data() + 8 + text.size();
  for (const auto& [name, t] : st.tensors) {
    if (!t.bytes.empty()) std::memcpy(body, t.bytes.data(), t.bytes.size());
    body += t.bytes.size();
  }
  return out;
}

namespace {
// Validates the header and returns views into `data` (which must outlive them).
void parse_views(const uint8_t* data, size_t size, const std::string& where, std::map<std::string, TensorView>& views,
                 std::map<std::string, std::string>& metadata) {
  if (size < 8) throw Error(where, "file of " + std::to_string(size) + " bytes is too short for a safetensors header");
  uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= uint64_t(data[i]) << (8 * i);
  if (len > kMaxHeader || len > size - 8)
    throw Error(where, "header length " + std::to_string(len) + " exceeds the file (" +
                           std::to_string(size) + " bytes)");
  check_json_limits(std::string_view(reinterpret_cast<const char*>(data + 8), size_t(len)), where);
  json header;
  try {
    header = json::parse(data + 8, data + 8 + len);
  } catch (const json::exception& e) {
    throw Error(where, std::string("header is not valid JSON: ") + e.what());
  }
  if (!header.is_object()) throw Error(where, "header is not a JSON object");
  const uint64_t body_size = size - 8 - len;
  const uint8_t* body = data + 8 + len;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const json& v = it.value();
    if (name == "__metadata__") {
      if (!v.is_object()) throw Error(where, "__metadata__ is not an object");
      for (auto m = v.begin(); m != v.end(); ++m) {
        if (!m.value().is_string()) throw Error(where, "__metadata__." + m.key() + " is not a string");
        metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const std::string at = where + ": tensor " + name;
    if (!v.is_object() || !v.contains("dtype") || !v.contains("shape") || !v.contains("data_offsets"))
      throw Error(at, "entry needs dtype, shape and data_offsets");
    TensorView t;
    if (!v["dtype"].is_string() || !parse_dtype(v["dtype"].get<std::string>(), t.dtype))
      throw Error(at, "unsupported dtype " + v["dtype"].dump());
    if (!v["shape"].is_array()) throw Error(at, "shape is not an array");
    uint64_t count = 1;
    for (const json& s : v["shape"]) {
      if (!s.is_number_unsigned()) throw Error(at, "shape entry " + s.dump() + " is not a non-negative integer");
      const uint64_t d = s.get<uint64_t>();
      if (d != 0 && count > (uint64_t(1) << 48) / d) throw Error(at, "shape is too large");
      count *= d;
      t.shape.push_back(int64_t(d));
    }
    const json& off = v["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      throw Error(at, "data_offsets must be two non-negative integers");
    const uint64_t begin = off[0].get<uint64_t>(), end = off[1].get<uint64_t>();
    if (begin > end || end > body_size)
      throw Error(at, "data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
                          ") lie outside the " + std::to_string(body_size) + "-byte data section");
    if (end - begin != count * dtype_size(t.dtype))
      throw Error(at, "data_offsets span " + std::to_string(end - begin) + " bytes but dtype and shape need " +
                          std::to_string(count * dtype_size(t.dtype)));
    t.data = body + begin;
    t.size = size_t(end - begin);
    ranges.push_back({begin, end});
    views.emplace(name, std::move(t));
  }
  std::sort(ranges.begin(), ranges.end());
  for (size_t i = 1; i < ranges.size(); ++i)
    if (ranges[i].first < ranges[i - 1].second) throw Error(where, "tensor data ranges overlap");
}
}  // namespace

int64_t TensorView::element_count() const {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  return n;
}

SafeTensors parse_safetensors(const uint8_t* data, size_t size, const std::string& where) {
  std::map<std::string, TensorView> views;
  SafeTensors st;
  parse_views(data, size, where, views, st.metadata);
  for (auto& [name, v] : views) {
    TensorData t;
    t.dtype = v.dtype;
    t.shape = std::move(v.shape);
    t.bytes.assign(v.data, v.data + v.size);
    st.tensors.emplace(name, std::move(t));
  }
  return st;
}

MappedSafeTensors::MappedSafeTensors(const std::filesystem::path& path) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(path.string(), std::string("cannot open: ") + std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    throw Error(path.string(), "not a regular file");
  }
  map_size_ = size_t(info.st_size);
  if (map_size_ > 0) {
    map_ = ::mmap(nullptr, map_size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (map_ == MAP_FAILED) {
      map_ = nullptr;
      const int err = errno;
      ::close(fd);
      throw Error(path.string(), std::string("cannot map: ") + std::strerror(err));
    }
  }
  ::close(fd);  // the mapping keeps the file
  try {
    parse_views(static_cast<const uint8_t*>(map_), map_size_, path.string(), tensors_, metadata_);
  } catch (...) {
    if (map_) ::munmap(map_, map_size_);
    map_ = nullptr;
    throw;
  }
}

MappedSafeTensors::~MappedSafeTensors() {
  if (map_) ::munmap(map_, map_size_);
}

MappedSafeTensors::MappedSafeTensors(MappedSafeTensors&& o) noexcept
    : path_(std::move(o.path_)), map_(o.map_), map_size_(o.map_size_), tensors_(std::move(o.tensors_)),
      metadata_(std::move(o.metadata_)) {
  o.map_ = nullptr;
  o.map_size_ = 0;
}

MappedSafeTensors& MappedSafeTensors::operator=(MappedSafeTensors&& o) noexcept {
  if (this != &o) {
    if (map_) ::munmap(map_, map_size_);
    path_ = std::move(o.path_);
    map_ = o.map_;
    map_size_ = o.map_size_;
    tensors_ = std::move(o.tensors_);
    metadata_ = std::move(o.metadata_);
    o.map_ = nullptr;
    o.map_size_ = 0;
  }
  return *this;
}

void MappedSafeTensors::release(const TensorView& t) const {
  if (!map_ || t.size == 0) return;
  // Whole pages inside the tensor only: its neighbours may still be needed.
  const uintptr_t page = uintptr_t(::sysconf(_SC_PAGESIZE));
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(t.data) + page - 1) / page * page;
  const uintptr_t end = (reinterpret_cast<uintptr_t>(t.data) + t.size) / page * page;
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_DONTNEED);
}

SafeTensors read_safetensors(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return parse_safetensors(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), path.string());
}

void write_safetensors(const std::filesystem::path& path, const SafeTensors& st) {
  const std::vector<uint8_t> bytes = serialize_safetensors(st);
  write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace occ::model
