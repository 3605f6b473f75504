#include "scenes/gen/terrain.h"

#include <cmath>

namespace occ::gen {
namespace {

template <typename Waves>
double wave_sum(const Waves& waves, const Vec2& p) {
  double h = 0;
  for (const auto& w : waves) h += w.amplitude * std::sin(w.k.dot(p) + w.phase);
  return h;
}

}  // namespace

Terrain Terrain::random(Rng& rng) {
  Terrain t;
  // A grade in a random direction: two in five towns nearly flat, most up to 3 %, a few steeper
  // (5 %: 2 m over the 40 m half grid, five layers).
  const double g = rng.chance(0.4)    ? rng.uniform(0, 0.006)
                   : rng.chance(0.85) ? rng.uniform(0.006, 0.03)
                                      : rng.uniform(0.03, 0.05);
  const double dir = rng.uniform(0, 2 * kPi);
  t.grade_ = g * direction(dir);
  for (auto& w : t.hills_) {
    const double wavelength = rng.uniform(140, 400);
    w.k = (2 * kPi / wavelength) * direction(rng.uniform(0, 2 * kPi));
    w.amplitude = rng.uniform(0, 0.7);
    w.phase = rng.uniform(0, 2 * kPi);
  }
  // Verges: embankments and ditches of up to ~1.5 m, mounds in parks, varying along the road.
  const double verge_scale = rng.chance(0.3) ? rng.uniform(0, 0.3) : rng.uniform(0.3, 1.1);
  t.verge_mean_ = rng.uniform(-0.3, 0.6) * verge_scale;
  for (auto& w : t.verge_) {
    const double wavelength = rng.uniform(25, 90);
    w.k = (2 * kPi / wavelength) * direction(rng.uniform(0, 2 * kPi));
    w.amplitude = verge_scale * rng.uniform(0.2, 0.6);
    w.phase = rng.uniform(0, 2 * kPi);
  }
  t.crown_ = rng.uniform(0.05, 0.2);
  t.verge_ramp_ = rng.uniform(2, 7);
  // Layer holding the ego's road: 0 in most real Occ3D frames, 1 or 2 in others.
  const double u = rng.uniform();
  t.lift_ = (u < 0.6 ? 0.0 : u < 0.85 ? 0.4 : 0.8) + rng.uniform(-0.12, 0.12);
  return t;
}

double Terrain::base_at(const Vec2& p) const {
  return grade_.dot(p) + wave_sum(hills_, p);
}

double Terrain::verge_at(const Vec2& p) const {
  return verge_mean_ + wave_sum(verge_, p);
}

}  // namespace occ::gen
