#include "render/render_scene.h"

#include <cmath>
#include <string>

#include "scenes/error.h"

namespace occ {

std::string_view mask_mode_name(MaskMode m) {
  switch (m) {
    case MaskMode::Show:
      return "show";
    case MaskMode::Dim:
      return "dim";
    case MaskMode::Hide:
      return "hide";
  }
  return "show";
}

std::optional<MaskMode> parse_mask_mode(std::string_view name) {
  if (name == "show") return MaskMode::Show;
  if (name == "dim") return MaskMode::Dim;
  if (name == "hide") return MaskMode::Hide;
  return std::nullopt;
}

std::string_view diff_mode_name(DiffMode m) {
  return m == DiffMode::All ? "all" : "errors";
}

std::optional<DiffMode> parse_diff_mode(std::string_view name) {
  if (name == "all") return DiffMode::All;
  if (name == "errors") return DiffMode::ErrorsOnly;
  return std::nullopt;
}

void RenderScene::validate() const {
  const std::string where = "render scene";
  grid.validate("render scene grid");
  if (truth) {
    truth->validate("render scene truth grid");
    if (truth->spec != grid.spec)
      throw Error(where, "the ground-truth grid has a different shape or extent than the forecast");
  }
  if (quality.supersample < 1 || quality.supersample > 4)
    throw Error(where, "supersample must be 1..4, got " + std::to_string(quality.supersample));
  if (quality.ao_samples < 1 || quality.ao_samples > 64)
    throw Error(where, "ao_samples must be 1..64, got " + std::to_string(quality.ao_samples));
  if (!(quality.ao_radius > 0.0f) || !std::isfinite(quality.ao_radius))
    throw Error(where, "ao_radius must be a positive number of metres");
  if (!std::isfinite(light.sun_azimuth_deg) || !std::isfinite(light.sun_elevation_deg) ||
      !std::isfinite(light.sun_intensity) || !std::isfinite(light.ambient_intensity))
    throw Error(where, "light parameters must be finite");
  if (light.sun_elevation_deg < 0.0f || light.sun_elevation_deg > 90.0f)
    throw Error(where, "sun elevation must be 0..90 degrees");
  if (light.sun_intensity < 0.0f || light.ambient_intensity < 0.0f)
    throw Error(where, "light intensities must be non-negative");
  for (size_t t = 0; t < trajectories.size(); ++t) {
    const auto& tr = trajectories[t];
    const std::string name = "trajectory " + std::to_string(t) +
                             (tr.label.empty() ? std::string() : " (" + tr.label + ")");
    if (!tr.start.allFinite()) throw Error(where, name + " has a non-finite start");
    for (const auto& p : tr.points)
      if (!p.allFinite()) throw Error(where, name + " has a non-finite waypoint");
    if (!(tr.radius > 0.0f) || !std::isfinite(tr.radius) || !std::isfinite(tr.height))
      throw Error(where, name + " needs a positive radius and a finite height");
  }
  if (!ego.position.allFinite() || !std::isfinite(ego.yaw_rad) || !ego.size.allFinite() ||
      (ego.size.array() <= 0.0f).any())
    throw Error(where, "ego vehicle needs a finite position and yaw and a positive size");
}

}  // namespace occ
