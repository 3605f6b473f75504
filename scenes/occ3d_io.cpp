// Occ3D labels.npz frames: semantics (required), mask_lidar and mask_camera (optional), each a
// (nx, ny, nz) uint8 array in C order over (x, y, z).
#include "scenes/occ3d_io.h"

#include <string>

#include "scenes/error.h"
#include "scenes/npy.h"

namespace occ {
namespace {

std::string shape_text(const std::vector<size_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

bool is_byte_dtype(const std::string& descr, bool allow_bool) {
  // One-byte integers have no byte order; numpy writes '|u1' but '<u1'/'=u1' mean the same.
  if (descr.size() != 3 || descr[2] != '1') return false;
  if (descr[0] != '|' && descr[0] != '<' && descr[0] != '>' && descr[0] != '=') return false;
  return descr[1] == 'u' || (allow_bool && descr[1] == 'b');
}

// Converts a Fortran-ordered (nx, ny, nz) byte array to C order in place.
void fortran_to_c_order(std::vector<uint8_t>& data, const GridSpec& spec) {
  std::vector<uint8_t> c(data.size());
  const size_t nx = size_t(spec.nx), ny = size_t(spec.ny), nz = size_t(spec.nz);
  for (size_t k = 0; k < nz; ++k)
    for (size_t j = 0; j < ny; ++j)
      for (size_t i = 0; i < nx; ++i) c[(i * ny + j) * nz + k] = data[(k * ny + j) * nx + i];
  data.swap(c);
}

std::vector<uint8_t> take_member(std::map<std::string, NpyArray>& members, const std::string& name,
                                 const GridSpec& spec, const std::string& where, bool is_mask) {
  NpyArray& a = members.at(name);
  const std::string member = "member " + name + ".npy";
  if (!is_byte_dtype(a.descr, is_mask))
    throw Error(where, member + " has dtype " + a.descr + ", expected |u1 (uint8)");
  std::vector<size_t> expected = {size_t(spec.nx), size_t(spec.ny), size_t(spec.nz)};
  if (a.shape != expected)
    throw Error(
        where, member + " has shape " + shape_text(a.shape) + ", expected " + shape_text(expected));
  if (a.fortran_order) fortran_to_c_order(a.data, spec);
  const uint8_t limit = is_mask ? 1 : kFree;
  // A branch-free max vectorises (this check is most of a frame's read time otherwise); the
  // offending voxel is only searched for when there is one.
  uint8_t largest = 0;
  for (uint8_t v : a.data) largest = v > largest ? v : largest;
  if (largest <= limit) return std::move(a.data);
  for (size_t n = 0; n < a.data.size(); ++n) {
    if (a.data[n] > limit) {
      size_t k = n % size_t(spec.nz), j = (n / size_t(spec.nz)) % size_t(spec.ny),
             i = n / (size_t(spec.nz) * size_t(spec.ny));
      throw Error(where, member + " has value " + std::to_string(int(a.data[n])) + " at voxel (" +
                             std::to_string(i) + ", " + std::to_string(j) + ", " +
                             std::to_string(k) + "); " +
                             (is_mask ? "masks must be 0 or 1" : "labels must be 0..17"));
    }
  }
  return std::move(a.data);
}

OccupancyGrid labels_from_members(std::map<std::string, NpyArray> members, const GridSpec& spec,
                                  const std::string& where) {
  if (!members.count("semantics")) {
    std::string names;
    for (const auto& [name, a] : members) names += (names.empty() ? "" : ", ") + name + ".npy";
    throw Error(where, "missing member semantics.npy (the archive has: " +
                           (names.empty() ? std::string("no .npy members") : names) + ")");
  }
  OccupancyGrid grid;
  grid.spec = spec;
  grid.semantics = take_member(members, "semantics", spec, where, false);
  if (members.count("mask_lidar"))
    grid.mask_lidar = take_member(members, "mask_lidar", spec, where, true);
  if (members.count("mask_camera"))
    grid.mask_camera = take_member(members, "mask_camera", spec, where, true);
  return grid;
}

}  // namespace

OccupancyGrid read_labels_npz(const std::filesystem::path& path, const GridSpec& spec) {
  return labels_from_members(read_npz(path), spec, path.string());
}

OccupancyGrid parse_labels_npz(const void* bytes, size_t size, const std::string& where,
                               const GridSpec& spec) {
  return labels_from_members(parse_npz(bytes, size, where), spec, where);
}

void write_labels_npz(const std::filesystem::path& path, const OccupancyGrid& grid) {
  const std::string where = path.string();
  grid.validate(where);
  std::vector<size_t> shape = {size_t(grid.spec.nx), size_t(grid.spec.ny), size_t(grid.spec.nz)};
  std::map<std::string, NpyArray> members;
  members["semantics"] = make_u8_array(shape, grid.semantics);
  if (grid.has_lidar_mask()) members["mask_lidar"] = make_u8_array(shape, grid.mask_lidar);
  if (grid.has_camera_mask()) members["mask_camera"] = make_u8_array(shape, grid.mask_camera);
  for (const char* mask : {"mask_lidar", "mask_camera"}) {
    auto it = members.find(mask);
    if (it == members.end()) continue;
    for (uint8_t v : it->second.data)
      if (v > 1) throw Error(where, std::string(mask) + " holds a value > 1; masks are 0/1");
  }
  write_npz(path, members, /*compress=*/true);
}

std::filesystem::path frame_labels_path(const std::filesystem::path& root, const Scene& scene,
                                        const Frame& frame) {
  return root / "gts" / scene.name / frame.token / "labels.npz";
}

}  // namespace occ
