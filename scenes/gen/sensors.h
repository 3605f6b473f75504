// Visibility masks by ray casting through the voxel grid (Amanatides-Woo DDA): every voxel a ray
// passes through before its first occupied voxel is observed, the hit voxel too; voxels behind
// occluders or outside every sensor's field of view stay 0 (as Occ3D defines its masks).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "scenes/grid.h"

namespace occ::gen {

// A spinning LiDAR, by default a 32-beam unit like nuScenes' HDL-32E (-30.67 to +10.67 deg).
struct LidarOptions {
  int beams = 32;
  int azimuth_steps = 1080;
  double min_elevation_deg = -30.67, max_elevation_deg = 10.67;
  Eigen::Vector3d position{0.94, 0.0, 1.04};  // ego frame; 1.84 m above the ground
  double max_range = 80;
  // Beams that hit the ground close by are sampled more sparsely in azimuth, keeping about
  // `ground_spacing` metres between neighbouring hits (they would revisit the same voxels).
  double ground_z = -0.6;  // top of the ground voxel layer, ego frame
  double ground_spacing = 0.25;
};

// A pinhole camera of the surround rig, looking along `yaw` (ego frame, level).
struct CameraSpec {
  const char* name;
  double yaw_deg, hfov_deg, vfov_deg;
  Eigen::Vector3d position;  // ego frame
};

// nuScenes-like six cameras: five at ~65 x 39 deg and the wider back camera.
std::array<CameraSpec, 6> default_camera_rig();

struct CameraOptions {
  double angular_step_deg = 0.6;  // ray spacing at the image centre
  double max_range = 80;
  // Image rows that look down at nearby ground are sampled more sparsely across, keeping about
  // `ground_spacing` metres between neighbouring hits (at most 4x the step).
  double ground_z = -0.6;
  double ground_spacing = 0.3;
};

// Both write spec.count() 0/1 values into `mask` (resized).
void lidar_mask(const OccupancyGrid& grid, std::vector<uint8_t>& mask, const LidarOptions& options = {});
void camera_mask(const OccupancyGrid& grid, std::vector<uint8_t>& mask,
                 const CameraOptions& options = {},
                 const std::array<CameraSpec, 6>& rig = default_camera_rig());

}  // namespace occ::gen
