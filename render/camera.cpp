#include "render/camera.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "scenes/error.h"

namespace occ {
namespace {

constexpr float kPi = 3.14159265358979f;
float radians(float deg) {
  return deg * kPi / 180.0f;
}

bool finite(const Eigen::Vector3f& v) {
  return v.allFinite();
}

}  // namespace

void Camera::validate() const {
  auto fail = [](const std::string& what) { throw Error("camera", what); };
  if (!finite(eye)) fail("eye is not finite");
  if (!finite(target)) fail("target is not finite");
  if (!finite(up)) fail("up is not finite");
  if ((target - eye).norm() < 1e-6f) fail("eye and target coincide");
  if (up.norm() < 1e-6f) fail("up vector is zero");
  const Eigen::Vector3f f = (target - eye).normalized();
  if (f.cross(up.normalized()).norm() < 1e-4f) fail("up vector is parallel to the view direction");
  if (width < 1 || height < 1 || width > 16384 || height > 16384)
    fail("image size " + std::to_string(width) + "x" + std::to_string(height) +
         " is outside 1..16384");
  if (projection == ProjectionKind::Perspective) {
    if (!std::isfinite(fov_y_deg) || fov_y_deg <= 0.0f || fov_y_deg >= 180.0f)
      fail("vertical field of view " + std::to_string(fov_y_deg) + " deg is outside (0, 180)");
  } else if (!std::isfinite(ortho_height) || ortho_height <= 0.0f) {
    fail("orthographic height must be positive");
  }
  if (!std::isfinite(near_clip) || near_clip <= 0.0f) fail("near clip must be positive");
  if (!std::isfinite(far_clip) || far_clip <= near_clip) fail("far clip must exceed near clip");
}

Eigen::Vector3f Camera::forward() const {
  return (target - eye).normalized();
}
Eigen::Vector3f Camera::right() const {
  return forward().cross(up).normalized();
}
Eigen::Vector3f Camera::true_up() const {
  return right().cross(forward());
}

Eigen::Matrix4f Camera::view_matrix() const {
  const Eigen::Vector3f f = forward(), r = right(), u = true_up();
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<1, 3>(0, 0) = r.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -r.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Eigen::Matrix4f Camera::projection_matrix() const {
  Eigen::Matrix4f m = Eigen::Matrix4f::Zero();
  const float n = near_clip, f = far_clip;
  if (projection == ProjectionKind::Perspective) {
    const float t = 1.0f / std::tan(radians(fov_y_deg) * 0.5f);
    m(0, 0) = t / aspect();
    m(1, 1) = t;
    m(2, 2) = -(f + n) / (f - n);
    m(2, 3) = -2.0f * f * n / (f - n);
    m(3, 2) = -1.0f;
  } else {
    const float hh = ortho_height * 0.5f, hw = hh * aspect();
    m(0, 0) = 1.0f / hw;
    m(1, 1) = 1.0f / hh;
    m(2, 2) = -2.0f / (f - n);
    m(2, 3) = -(f + n) / (f - n);
    m(3, 3) = 1.0f;
  }
  return m;
}

std::optional<Camera::Projected> Camera::project(const Eigen::Vector3f& world) const {
  const Eigen::Vector3f d = world - eye;
  const float depth = d.dot(forward());
  float ndc_x, ndc_y;
  if (projection == ProjectionKind::Perspective) {
    if (depth <= 1e-6f) return std::nullopt;
    const float t = std::tan(radians(fov_y_deg) * 0.5f);
    ndc_x = d.dot(right()) / (depth * t * aspect());
    ndc_y = d.dot(true_up()) / (depth * t);
  } else {
    if (depth < 0.0f) return std::nullopt;
    const float hh = ortho_height * 0.5f;
    ndc_x = d.dot(right()) / (hh * aspect());
    ndc_y = d.dot(true_up()) / hh;
  }
  Projected p;
  p.pixel =
      Eigen::Vector2f((ndc_x + 1.0f) * 0.5f * float(width), (1.0f - ndc_y) * 0.5f * float(height));
  p.depth = depth;
  return p;
}

void Camera::ray(float px, float py, Eigen::Vector3f& origin, Eigen::Vector3f& direction) const {
  const float ndc_x = 2.0f * px / float(width) - 1.0f;
  const float ndc_y = 1.0f - 2.0f * py / float(height);
  const Eigen::Vector3f f = forward(), r = right(), u = true_up();
  if (projection == ProjectionKind::Perspective) {
    const float t = std::tan(radians(fov_y_deg) * 0.5f);
    origin = eye;
    direction = (f + (ndc_x * t * aspect()) * r + (ndc_y * t) * u).normalized();
  } else {
    const float hh = ortho_height * 0.5f;
    origin = eye + (ndc_x * hh * aspect()) * r + (ndc_y * hh) * u;
    direction = f;
  }
}

const std::vector<std::string>& camera_preset_names() {
  static const std::vector<std::string> names = {"bev", "chase", "front", "orbit", "overview"};
  return names;
}

Camera camera_preset(std::string_view name, const GridSpec& spec, int width, int height,
                     const PresetOptions& options) {
  Camera cam;
  cam.width = width;
  cam.height = height;
  const Eigen::Vector3f lo = spec.origin, hi = spec.max_corner();
  const Eigen::Vector3f centre = 0.5f * (lo + hi);
  const float ground = options.ego_height;
  if (!std::isfinite(ground)) throw Error("camera", "ego height is not finite");
  auto fov = [&](float preset) { return options.fov_y_deg > 0.0f ? options.fov_y_deg : preset; };
  auto dist = [&](float preset) { return options.distance > 0.0f ? options.distance : preset; };

  if (name == "bev") {
    // Straight down, x (forward) up in the image: right() = forward x up = -y, so y (left) is
    // on the image's left as on a map.
    cam.projection = ProjectionKind::Orthographic;
    cam.eye = Eigen::Vector3f(centre.x(), centre.y(), hi.z() + 10.0f);
    cam.target = Eigen::Vector3f(centre.x(), centre.y(), lo.z());
    cam.up = Eigen::Vector3f(1.0f, 0.0f, 0.0f);
    const float ex = hi.x() - lo.x(), ey = hi.y() - lo.y();
    cam.ortho_height = std::max(ex, ey / (float(std::max(width, 1)) / float(std::max(height, 1))));
    cam.near_clip = 0.01f;
    cam.far_clip = (hi.z() - lo.z()) + 50.0f;
  } else if (name == "chase") {
    const float d = dist(15.0f);
    const float pitch = radians(24.0f);
    cam.eye = Eigen::Vector3f(-d * std::cos(pitch), 0.0f, ground + d * std::sin(pitch));
    cam.target = Eigen::Vector3f(14.0f, 0.0f, ground);
    cam.fov_y_deg = fov(60.0f);
  } else if (name == "front") {
    // Just ahead of the bumper of the built-in car so the ego's own mesh never fills the view.
    cam.eye = Eigen::Vector3f(2.4f, 0.0f, ground + 1.5f);
    cam.target = Eigen::Vector3f(30.0f, 0.0f, ground + 0.8f);
    cam.fov_y_deg = fov(70.0f);
  } else if (name == "orbit") {
    const float d = dist(24.0f);
    const float yaw = radians(options.yaw_deg), pitch = radians(options.pitch_deg);
    if (!std::isfinite(yaw) || !std::isfinite(pitch) || std::abs(options.pitch_deg) >= 89.9f)
      throw Error("camera", "orbit pitch must be finite and within (-89.9, 89.9) degrees");
    cam.target = Eigen::Vector3f(0.0f, 0.0f, ground);
    cam.eye = cam.target + d * Eigen::Vector3f(-std::cos(pitch) * std::cos(yaw),
                                               std::cos(pitch) * std::sin(yaw), std::sin(pitch));
    cam.fov_y_deg = fov(50.0f);
  } else if (name == "overview") {
    // Oblique from behind; without an explicit distance the camera backs off until all eight
    // grid corners are inside the frame, whatever the aspect ratio.
    const float extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    const float pitch = radians(46.0f);
    cam.target = Eigen::Vector3f(centre.x() + 0.05f * extent, centre.y(), lo.z());
    cam.fov_y_deg = fov(45.0f);
    cam.width = std::max(width, 1);
    cam.height = std::max(height, 1);
    const Eigen::Vector3f dir(-std::cos(pitch), 0.0f, std::sin(pitch));
    auto frames_grid = [&](const Camera& c) {
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3f p(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(),
                                k & 4 ? hi.z() : lo.z());
        const auto pr = c.project(p);
        if (!pr || pr->pixel.x() < 0.0f || pr->pixel.y() < 0.0f || pr->pixel.x() > float(c.width) ||
            pr->pixel.y() > float(c.height))
          return false;
      }
      return true;
    };
    float d = dist(0.6f * extent);
    cam.eye = cam.target + d * dir;
    for (int step = 0; options.distance <= 0.0f && step < 60 && !frames_grid(cam); ++step) {
      d *= 1.04f;
      cam.eye = cam.target + d * dir;
    }
    cam.width = width;
    cam.height = height;
  } else {
    std::string known;
    for (const auto& n : camera_preset_names()) known += (known.empty() ? "" : ", ") + n;
    throw Error("camera", "unknown view '" + std::string(name) + "' (known: " + known + ")");
  }
  if (!(options.distance >= 0.0f)) throw Error("camera", "distance must be non-negative");
  cam.validate();
  return cam;
}

Camera custom_camera(const Eigen::Vector3f& eye, const Eigen::Vector3f& target,
                     const Eigen::Vector3f& up, float fov_y_deg, int width, int height) {
  Camera cam;
  cam.eye = eye;
  cam.target = target;
  cam.up = up;
  cam.fov_y_deg = fov_y_deg;
  cam.width = width;
  cam.height = height;
  cam.validate();
  return cam;
}

bool is_top_down(const Camera& camera) {
  if (camera.projection != ProjectionKind::Orthographic) return false;
  const Eigen::Vector3f f = camera.forward();
  const Eigen::Vector3f u = camera.true_up();
  return f.z() < -0.99999f && u.x() > 0.99999f;
}

}  // namespace occ
