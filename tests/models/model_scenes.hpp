#pragma once
// Small scenes built in code for the model tests.

#include <cmath>

#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"

namespace cascade::models::test {

/// Fills [lo, hi] with a cubic lattice of spacing dx (points at lo + (k + ½) dx).
inline void fill_block(ParticleSet& p, const Vec3& lo, const Vec3& hi, double dx, const Vec3& velocity = {0, 0, 0}) {
  int count[3];
  for (int a = 0; a < 3; ++a) count[a] = static_cast<int>(std::floor((hi[a] - lo[a]) / dx + 1e-9));
  for (int k = 0; k < count[2]; ++k)
    for (int j = 0; j < count[1]; ++j)
      for (int i = 0; i < count[0]; ++i)
        p.add(static_cast<std::uint32_t>(p.size()),
              {lo[0] + (i + 0.5) * dx, lo[1] + (j + 0.5) * dx, lo[2] + (k + 0.5) * dx}, velocity);
}

/// Koshizuka & Oka's dam break in a periodic slab: column L × 2L against the wall x = 0 in a
/// tank 4L long, `cells` particles across L.
inline SphSystem dam_break(double L, int cells, double alpha = 0.02) {
  const double dx = L / cells;
  SphSettings s;
  s.spacing = dx;
  s.viscosity = alpha;
  s.gravity = {0, 0, -9.81};
  s.domain.box = {{-0.25 * L, 0, -0.25 * L}, {4.25 * L, 8 * dx, 3 * L}};
  s.domain.periodic = {false, true, false};
  s.walls = {Wall{{0, 0, 0}, {1, 0, 0}, -1, "left wall"}, Wall{{4 * L, 0, 0}, {-1, 0, 0}, -1, "right wall"},
             Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  s.dt = 1.0;  // replaced below, once the sound speed is known
  s.allow_large_dt = true;
  ParticleSet p;
  fill_block(p, {0, 0, 0}, {L, 8 * dx, 2 * L}, dx);
  SphSystem probe(s, p);
  s.dt = 0.25 * probe.critical_time_step();
  s.allow_large_dt = false;
  return SphSystem(s, std::move(p));
}

}  // namespace cascade::models::test
