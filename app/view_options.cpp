#include "app/view_options.h"

#include <cstdio>
#include <sstream>

#include "scenes/error.h"

namespace occ::app {
namespace {

Eigen::Vector3f parse_vec3(const std::string& s, const char* what) {
  std::stringstream ss(s);
  Eigen::Vector3f v;
  char c1 = 0, c2 = 0;
  if (!(ss >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !v.allFinite())
    throw Error(std::string("--") + what, "expected X,Y,Z in metres, got '" + s + "'");
  return v;
}

}  // namespace

void add_camera_options(CLI::App* cmd, CameraArgs& a, const std::string& view_help) {
  cmd->add_option("--view", a.view, view_help)->capture_default_str();
  cmd->add_option("--yaw", a.yaw, "orbit: azimuth in degrees (0 = from behind)")
      ->capture_default_str();
  cmd->add_option("--pitch", a.pitch, "orbit: elevation in degrees")->capture_default_str();
  cmd->add_option("--distance", a.distance,
                  "chase/orbit/overview: metres from the target (0 = preset)");
  cmd->add_option("--fov", a.fov, "vertical field of view in degrees (0 = preset; custom: 55)");
  cmd->add_option("--eye", a.eye, "custom view: camera position X,Y,Z (ego frame, metres)");
  cmd->add_option("--target", a.target, "custom view: look-at point X,Y,Z");
  cmd->add_option("--up", a.up, "custom view: up vector")->capture_default_str();
  cmd->add_option("--ortho", a.ortho,
                  "custom view: orthographic, covering this many metres of image height");
  cmd->add_option("--clip", a.clip, "custom view: near and far clip planes NEAR,FAR in metres");
}

views::CameraChoice camera_choice(const CameraArgs& a) {
  views::CameraChoice c;
  c.view = a.view;
  c.preset.yaw_deg = a.yaw;
  c.preset.pitch_deg = a.pitch;
  c.preset.distance = a.distance;
  c.preset.fov_y_deg = a.fov;
  if (a.view != "custom") return c;
  if (a.eye.empty() || a.target.empty())
    throw Error("--view custom", "needs --eye X,Y,Z and --target X,Y,Z");
  c.eye = parse_vec3(a.eye, "eye");
  c.target = parse_vec3(a.target, "target");
  c.up = parse_vec3(a.up, "up");
  c.fov_y_deg = a.fov > 0 ? a.fov : 55.0f;
  if (a.ortho < 0) throw Error("--ortho", "must be positive");
  if (a.ortho > 0) c.ortho_height = a.ortho;
  if (!a.clip.empty()) {
    float n = 0, f = 0;
    char comma = 0, extra = 0;
    if (std::sscanf(a.clip.c_str(), "%f%c%f%c", &n, &comma, &f, &extra) != 3 || comma != ',')
      throw Error("--clip", "expected NEAR,FAR in metres, got '" + a.clip + "'");
    c.clip = std::make_pair(n, f);
  }
  return c;
}

std::pair<int, int> parse_size(const std::string& s, int min_side) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') ||
      w < min_side || h < min_side || w > 16384 || h > 16384)
    throw Error("--size",
                "expected WIDTHxHEIGHT (" + std::to_string(min_side) + "..16384), got '" + s + "'");
  return {w, h};
}

}  // namespace occ::app
