// The studio's one camera, shared by every viewport: starts from a named preset (render/camera.h)
// and is then orbited, panned and zoomed with the mouse. Pure geometry, no UI.
#pragma once

#include <string>

#include "render/camera.h"
#include "scenes/grid.h"

namespace occ::studio {

class ViewCamera {
 public:
  // "chase" at 16:9 until the first viewport size is known.
  ViewCamera();

  // Throws occ::Error for an unknown preset name.
  void apply_preset(const std::string& name, const GridSpec& spec, float ego_height, int width,
                    int height);
  // The camera for a viewport of width x height: an unmoved preset is re-derived for the size
  // (bev and overview fit the grid to the aspect ratio), a moved one keeps its pose.
  Camera at_size(int width, int height, const GridSpec& spec, float ego_height) const;

  // Mouse drags in viewport pixels; a drag orbits about the target (an orthographic view turns
  // perspective), pan slides eye and target in the image plane, zoom (wheel steps, + = closer)
  // scales the distance or the orthographic height.
  void orbit(float dx_px, float dy_px);
  void pan(float dx_px, float dy_px, int viewport_height);
  void zoom(float steps);

  const std::string& preset() const { return preset_; }
  bool moved() const { return moved_; }
  const Camera& pose() const { return camera_; }
  float yaw_deg() const;    // azimuth of the eye about the target, 0 = behind (-x), 90 = left
  float pitch_deg() const;  // elevation of the eye above the target

 private:
  std::string preset_ = "chase";
  Camera camera_;
  bool moved_ = false;
};

}  // namespace occ::studio
