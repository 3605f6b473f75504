// A semantic occupancy grid in the Occ3D layout: uint8 labels in C order over axes (x, y, z),
// x forward and y left in the ego frame of its sample, z up; optional LiDAR and camera masks.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "scenes/classes.h"

namespace occ {

struct GridSpec {
  int nx = 200, ny = 200, nz = 16;
  float voxel_size = 0.4f;                        // metres, cubic voxels
  Eigen::Vector3f origin{-40.0f, -40.0f, -1.0f};  // metric position of the grid's min corner

  static GridSpec occ3d() { return GridSpec{}; }

  size_t count() const { return size_t(nx) * size_t(ny) * size_t(nz); }
  // C-order linear index of voxel (i, j, k), the same as numpy's ravel of shape (nx, ny, nz).
  size_t index(int i, int j, int k) const {
    return (size_t(i) * size_t(ny) + size_t(j)) * size_t(nz) + size_t(k);
  }
  bool contains(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz;
  }
  Eigen::Vector3f voxel_center(int i, int j, int k) const {
    return origin + voxel_size * Eigen::Vector3f(i + 0.5f, j + 0.5f, k + 0.5f);
  }
  Eigen::Vector3f max_corner() const {
    return origin + voxel_size * Eigen::Vector3f(float(nx), float(ny), float(nz));
  }
  // Voxel containing metric point p (half-open cells), or nullopt outside the grid.
  std::optional<Eigen::Vector3i> locate(const Eigen::Vector3f& p) const;

  bool operator==(const GridSpec& o) const {
    return nx == o.nx && ny == o.ny && nz == o.nz && voxel_size == o.voxel_size && origin == o.origin;
  }
  bool operator!=(const GridSpec& o) const { return !(*this == o); }
};

using ClassHistogram = std::array<uint64_t, kNumClasses>;

struct OccupancyGrid {
  GridSpec spec;
  std::vector<uint8_t> semantics;    // spec.count() labels, 0..17
  std::vector<uint8_t> mask_lidar;   // spec.count() 0/1 values, or empty when absent
  std::vector<uint8_t> mask_camera;  // spec.count() 0/1 values, or empty when absent

  // An all-free grid (no masks).
  static OccupancyGrid empty(const GridSpec& spec = GridSpec::occ3d());

  uint8_t at(int i, int j, int k) const { return semantics[spec.index(i, j, k)]; }
  uint8_t& at(int i, int j, int k) { return semantics[spec.index(i, j, k)]; }
  bool occupied(int i, int j, int k) const { return at(i, j, k) != kFree; }
  bool has_lidar_mask() const { return !mask_lidar.empty(); }
  bool has_camera_mask() const { return !mask_camera.empty(); }

  ClassHistogram histogram() const;
  size_t occupied_count() const;
  // Throws occ::Error(where, ...) when sizes disagree with spec or a label is > 17.
  void validate(const std::string& where) const;
};

}  // namespace occ
