#include "views/camera_choice.h"

#include "views/panel_text.h"

namespace occ::views {
namespace {

std::string exact3(const Eigen::Vector3f& v) {
  return exact(v.x()) + "," + exact(v.y()) + "," + exact(v.z());
}

}  // namespace

Camera choose_camera(const CameraChoice& c, const GridSpec& spec, int width, int height,
                     float ego_height) {
  if (c.view != "custom") {
    PresetOptions po = c.preset;
    po.ego_height = ego_height;
    return camera_preset(c.view, spec, width, height, po);
  }
  Camera cam = custom_camera(c.eye, c.target, c.up, c.fov_y_deg, width, height);
  if (c.ortho_height) {
    cam.projection = ProjectionKind::Orthographic;
    cam.ortho_height = *c.ortho_height;
  }
  if (c.clip) std::tie(cam.near_clip, cam.far_clip) = *c.clip;
  cam.validate();
  return cam;
}

CameraChoice custom_choice(const Camera& camera) {
  CameraChoice c;
  c.view = "custom";
  c.eye = camera.eye;
  c.target = camera.target;
  c.up = camera.up;
  c.fov_y_deg = camera.fov_y_deg;
  if (camera.projection == ProjectionKind::Orthographic) c.ortho_height = camera.ortho_height;
  const Camera defaults;
  if (camera.near_clip != defaults.near_clip || camera.far_clip != defaults.far_clip)
    c.clip = std::make_pair(camera.near_clip, camera.far_clip);
  return c;
}

std::vector<std::string> camera_arguments(const CameraChoice& c) {
  std::vector<std::string> a{"--view", c.view};
  if (c.view != "custom") {
    const PresetOptions defaults;
    if (c.preset.yaw_deg != defaults.yaw_deg) a.insert(a.end(), {"--yaw", exact(c.preset.yaw_deg)});
    if (c.preset.pitch_deg != defaults.pitch_deg)
      a.insert(a.end(), {"--pitch", exact(c.preset.pitch_deg)});
    if (c.preset.distance != defaults.distance)
      a.insert(a.end(), {"--distance", exact(c.preset.distance)});
    if (c.preset.fov_y_deg != defaults.fov_y_deg)
      a.insert(a.end(), {"--fov", exact(c.preset.fov_y_deg)});
    return a;
  }
  a.insert(a.end(), {"--eye", exact3(c.eye), "--target", exact3(c.target), "--up", exact3(c.up),
                     "--fov", exact(c.fov_y_deg)});
  if (c.ortho_height) a.insert(a.end(), {"--ortho", exact(*c.ortho_height)});
  if (c.clip) a.insert(a.end(), {"--clip", exact(c.clip->first) + "," + exact(c.clip->second)});
  return a;
}

}  // namespace occ::views
