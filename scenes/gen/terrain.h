// Relief of a generated town: a smooth road-level height field (a grade the ego drives on, long
// hills), road crowns, and verges that rise or fall away from the roads (embankments, ditches,
// mounds), so the ground of a frame lands in different z layers as in real Occ3D frames. Also the
// ego frame's ground height of the scene (real frames hold their road in layer 0, 1 or 2).
// Heights in metres, global map frame; drawn once per scene.
#pragma once

#include <array>

#include "scenes/gen/geometry.h"
#include "scenes/gen/rng.h"

namespace occ::gen {

class Terrain {
 public:
  Terrain() = default;  // flat: every height 0, ground in layer 0
  static Terrain random(Rng& rng);

  // Height of the road-level surface at p (grade plus long hills).
  double base_at(const Vec2& p) const;
  // Extra height of ground away from the roads at p, before the ramp from the kerb.
  double verge_at(const Vec2& p) const;
  // Road crown: the centre line is this much above the road edges.
  double crown() const { return crown_; }
  // Width over which a verge ramps from the sidewalk's outer edge to its full height.
  double verge_ramp() const { return verge_ramp_; }
  // Ego-frame height of the ground under the ego above the centre of grid layer 0.
  double ego_ground_lift() const { return lift_; }

 private:
  struct Wave {
    Vec2 k = Vec2::Zero();  // wave vector, rad/m
    double amplitude = 0, phase = 0;
  };
  Vec2 grade_ = Vec2::Zero();  // metres per metre
  std::array<Wave, 2> hills_{};
  std::array<Wave, 3> verge_{};
  double verge_mean_ = 0;
  double crown_ = 0, verge_ramp_ = 4, lift_ = 0;
};

}  // namespace occ::gen
