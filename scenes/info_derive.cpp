// Speeds and statuses an info file leaves out (info_derive.h).
#include "scenes/info_derive.h"

#include <algorithm>

namespace occ::info_json {

void derive_ego_speeds(Scene& scene, const std::vector<bool>& derive) {
  const size_t n = scene.frames.size();
  for (size_t k = 0; k < n; ++k) {
    if (!derive[k]) continue;
    Frame& f = scene.frames[k];
    if (n >= 2) {
      // Frames are strictly time-ordered (checked by the reader), so dt > 0. On a curve the
      // chord underestimates the arc by 1 - sin(h/2) / (h/2) for a heading change h over the
      // difference: under 1 % while the ego turns less than 28 degrees in that time (1 s).
      const Frame& a = scene.frames[k == 0 ? 0 : k - 1];
      const Frame& b = scene.frames[std::min(k + 1, n - 1)];
      const double dt = b.timestamp - a.timestamp;
      f.ego_speed = (b.ego_to_global.translation() - a.ego_to_global.translation()).norm() / dt;
      f.ego_speed_source = EgoSpeedSource::Poses;
    } else if (!f.ego_future.points.empty() && f.ego_future.valid[0]) {
      f.ego_speed = f.ego_future.points[0].norm() / kStepSeconds;
      f.ego_speed_source = EgoSpeedSource::EgoFuture;
    } else {
      f.ego_speed = 0;
      f.ego_speed_source = EgoSpeedSource::Unknown;
    }
  }
}

}  // namespace occ::info_json
