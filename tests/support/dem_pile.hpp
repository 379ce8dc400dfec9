#pragma once
// The poured pile the sphere DEM is checked on (tests/dem, tests/gpu): 768 spheres falling into a
// box or a periodic column, with friction, and by variant rolling friction and cohesion, liquid
// bridges or JKR adhesion, under Hertz–Mindlin or the linear law.
#include <cstdint>

#include "cascade/core/random.hpp"
#include "cascade/dem/dem_system.hpp"

namespace cascade::test {

/// How the pile is made: the law, periodic across x and y (over the floor) or walled, and which
/// extra terms of the law its glass has.
struct PileOptions {
  ContactLaw law = ContactLaw::kHertzMindlin;
  bool periodic = false;
  bool rolling_and_cohesion = false;  ///< rolling friction 0.1, SJKR cohesion 2e4 J/m³
  bool wet = false;                   ///< liquid bridges
  bool sticky = false;                ///< JKR adhesion
};

/// 768 spheres of 0.8–1 mm on a lattice in a 30 × 30 × 60 mm box, falling at 0.3 m/s with a
/// random spread (and 4 m/s along x when periodic: every one wraps within a few thousand steps).
inline DemSystem dense_pile(const PileOptions& o) {
  Material m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = 5e7;
  m.poisson_ratio = 0.25;
  m.restitution = 0.4;
  m.friction = 0.5;
  if (o.rolling_and_cohesion) m.rolling_friction = 0.1, m.cohesion_energy_density = 2e4;
  if (o.wet) m.surface_tension = 0.07, m.contact_angle = 20, m.liquid_volume = 1e-12;
  if (o.sticky) m.work_of_adhesion = 0.05;
  DemSettings s;
  s.dt = 2e-6;
  s.law = o.law;
  s.gravity = {0, 0, -9.81};
  s.materials = {m};
  s.domain = {{0, 0, 0}, {0.03, 0.03, 0.06}};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}, Wall{{0, 0, 0}, {1, 0, 0}, -1, "x-"},
             Wall{{0.03, 0, 0}, {-1, 0, 0}, -1, "x+"}, Wall{{0, 0, 0}, {0, 1, 0}, -1, "y-"},
             Wall{{0, 0.03, 0}, {0, -1, 0}, -1, "y+"}};
  if (o.periodic) s.walls.resize(1), s.periodic = {true, true, false};  // the wrap in the integrator too
  Random rng(3);
  Particles p;
  std::uint32_t id = 0;
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i, ++id)
        p.add(id, 1e-3 * rng.uniform(0.8, 1.0), m, 0, {0.0015 + 0.0021 * i, 0.0015 + 0.0021 * j, 0.0011 + 0.0021 * k},
              {rng.uniform(-0.2, 0.2) + (o.periodic ? 4.0 : 0.0), rng.uniform(-0.2, 0.2), -0.3}, {0, 0, 0});
  return DemSystem(s, p);
}

/// The piles the step backends are checked on (tests/gpu).
enum class PileKind { kWalled, kPeriodic, kLinear, kWet, kSticky };

inline const char* pile_name(PileKind k) {
  switch (k) {
    case PileKind::kWalled: return "walled, rolling friction and cohesion";
    case PileKind::kPeriodic: return "periodic in x and y";
    case PileKind::kLinear: return "linear law";
    case PileKind::kWet: return "liquid bridges";
    case PileKind::kSticky: return "JKR adhesion";
  }
  return "?";
}

inline DemSystem dense_pile(PileKind kind) {
  PileOptions o;
  o.law = kind == PileKind::kLinear ? ContactLaw::kLinear : ContactLaw::kHertzMindlin;
  o.periodic = kind == PileKind::kPeriodic;
  o.rolling_and_cohesion = kind == PileKind::kWalled;
  o.wet = kind == PileKind::kWet;
  o.sticky = kind == PileKind::kSticky;
  return dense_pile(o);
}

}  // namespace cascade::test
