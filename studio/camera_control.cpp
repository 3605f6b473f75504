#include "studio/camera_control.h"

#include <algorithm>
#include <cmath>

namespace occ::studio {
namespace {

constexpr float kPi = 3.14159265358979f;
constexpr float kDegPerPixelYaw = 0.4f, kDegPerPixelPitch = 0.3f;
constexpr float kMinPitchDeg = -5.0f, kMaxPitchDeg = 89.0f;
constexpr float kZoomPerStep = 0.9f;
constexpr float kMinDistance = 2.0f, kMaxDistance = 500.0f;

float radians(float d) {
  return d * kPi / 180.0f;
}
float degrees(float r) {
  return r * 180.0f / kPi;
}

}  // namespace

ViewCamera::ViewCamera() {
  camera_ = camera_preset("chase", GridSpec::occ3d(), 1280, 720);
}

void ViewCamera::apply_preset(const std::string& name, const GridSpec& spec, float ego_height,
                              int width, int height) {
  PresetOptions options;
  options.ego_height = ego_height;
  camera_ = camera_preset(name, spec, std::max(width, 1), std::max(height, 1), options);
  preset_ = name;
  moved_ = false;
}

Camera ViewCamera::at_size(int width, int height, const GridSpec& spec, float ego_height) const {
  Camera c;
  if (!moved_) {
    PresetOptions options;
    options.ego_height = ego_height;
    c = camera_preset(preset_, spec, std::max(width, 1), std::max(height, 1), options);
  } else {
    c = camera_;
  }
  c.width = std::max(width, 1);
  c.height = std::max(height, 1);
  return c;
}

float ViewCamera::yaw_deg() const {
  const Eigen::Vector3f v = camera_.eye - camera_.target;
  return degrees(std::atan2(v.y(), -v.x()));
}

float ViewCamera::pitch_deg() const {
  const Eigen::Vector3f v = camera_.eye - camera_.target;
  return degrees(std::asin(std::clamp(v.z() / std::max(v.norm(), 1e-6f), -1.0f, 1.0f)));
}

void ViewCamera::orbit(float dx_px, float dy_px) {
  float distance = (camera_.eye - camera_.target).norm();
  float yaw = yaw_deg(), pitch = pitch_deg();
  if (camera_.projection == ProjectionKind::Orthographic) {
    // Leave the map view for a perspective one that sees about as much.
    distance = std::clamp(camera_.ortho_height * 0.9f, kMinDistance, kMaxDistance);
    camera_.projection = ProjectionKind::Perspective;
    camera_.fov_y_deg = 50.0f;
    camera_.near_clip = 0.1f;
    camera_.far_clip = 1000.0f;
    yaw = 0.0f;
    pitch = 80.0f;
  }
  yaw -= dx_px * kDegPerPixelYaw;
  pitch = std::clamp(pitch + dy_px * kDegPerPixelPitch, kMinPitchDeg, kMaxPitchDeg);
  const float y = radians(yaw), p = radians(pitch);
  camera_.eye = camera_.target + distance * Eigen::Vector3f(-std::cos(p) * std::cos(y),
                                                            std::cos(p) * std::sin(y), std::sin(p));
  camera_.up = Eigen::Vector3f(0.0f, 0.0f, 1.0f);
  moved_ = true;
}

void ViewCamera::pan(float dx_px, float dy_px, int viewport_height) {
  const float h = float(std::max(viewport_height, 1));
  const float metres_per_pixel = camera_.projection == ProjectionKind::Orthographic
                                     ? camera_.ortho_height / h
                                     : 2.0f * (camera_.eye - camera_.target).norm() *
                                           std::tan(radians(camera_.fov_y_deg) * 0.5f) / h;
  const Eigen::Vector3f shift =
      metres_per_pixel * (-dx_px * camera_.right() + dy_px * camera_.true_up());
  camera_.eye += shift;
  camera_.target += shift;
  moved_ = true;
}

void ViewCamera::zoom(float steps) {
  const float factor = std::pow(kZoomPerStep, steps);
  if (camera_.projection == ProjectionKind::Orthographic) {
    camera_.ortho_height = std::clamp(camera_.ortho_height * factor, 4.0f, 400.0f);
  } else {
    const Eigen::Vector3f v = camera_.eye - camera_.target;
    const float d = std::clamp(v.norm() * factor, kMinDistance, kMaxDistance);
    camera_.eye = camera_.target + v.normalized() * d;
  }
  moved_ = true;
}

}  // namespace occ::studio
