// numpy .npy arrays and .npz archives (zip via libzip), read and written byte-compatibly with
// numpy: format versions 1.0, 2.0 and 3.0, dtype/shape/order parsed from the header dict.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace occ {

struct NpyArray {
  std::string descr;  // numpy dtype string, e.g. "|u1", "<f4", "<i4", "<f8", "|b1"
  std::vector<size_t> shape;
  bool fortran_order = false;
  std::vector<uint8_t> data;  // raw element bytes, as stored

  size_t element_count() const;
  size_t item_size() const;  // from descr
};

// Parses one .npy image; `where` names the file (and member) in errors.
NpyArray parse_npy(const void* bytes, size_t size, const std::string& where);
// The same, keeping `bytes` as the array's data (no copy of the payload).
NpyArray parse_npy(std::vector<uint8_t>&& bytes, const std::string& where);
// Serialises as numpy.save would (version 1.0 header padded to 64 bytes; 2.0 if it must grow).
std::vector<uint8_t> serialize_npy(const NpyArray& array);

NpyArray read_npy(const std::filesystem::path& path);
void write_npy(const std::filesystem::path& path, const NpyArray& array);  // atomic

// The largest .npy or .npz file read, and the most bytes an .npz's members may declare (all
// together, checked before any is inflated): a hostile header or a zip bomb is refused before
// anything that size is allocated. An Occ3D frame is 1.9 MB inflated, a 6-step forecast 3.8 MB.
constexpr uint64_t kMaxArrayBytes = uint64_t(2) << 30;  // 2 GiB

// Members keyed by name without ".npy" (as numpy.load(...).files lists them).
std::map<std::string, NpyArray> read_npz(const std::filesystem::path& path);
// The same from an archive in memory; `where` names it in errors.
std::map<std::string, NpyArray> parse_npz(const void* bytes, size_t size, const std::string& where);
// Atomic; deflate like numpy.savez_compressed when `compress`, stored like numpy.savez otherwise.
void write_npz(const std::filesystem::path& path, const std::map<std::string, NpyArray>& members,
               bool compress = true);

// Typed helpers.
NpyArray make_u8_array(std::vector<size_t> shape, std::vector<uint8_t> values);

}  // namespace occ
