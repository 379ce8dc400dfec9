#pragma once
// The water scenes the step backends are checked on (tests/gpu): spring-mass water splashing in
// a box (walled, or periodic across x and y over a floor) with a jelly cube of bonded particles
// falling into it; an SPH dam break (walled, or periodic across y as the Koshizuka & Oka scene).
#include <cmath>
#include <cstdint>
#include <vector>

#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"

namespace cascade::test {

inline models::SpringMassSystem jelly_in_water(bool periodic) {
  using namespace models;
  const double r = 0.01, dx = 2.05 * r;
  SpringMassSettings s;
  s.radius = r;
  s.spring = 8000, s.damping = 0.5, s.shear = 0.5, s.attraction = 20;
  s.bond_stiffness = 4000, s.bond_damping = 0.2;
  s.gravity = {0, 0, -9.81};
  s.domain.box = {{0, 0, 0}, {0.3, 0.3, 0.5}};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  if (periodic)
    s.domain.periodic = {true, true, false};
  else
    s.walls.insert(s.walls.end(), {Wall{{0, 0, 0}, {1, 0, 0}, -1, "x-"}, Wall{{0.3, 0, 0}, {-1, 0, 0}, -1, "x+"},
                                   Wall{{0, 0, 0}, {0, 1, 0}, -1, "y-"}, Wall{{0, 0.3, 0}, {0, -1, 0}, -1, "y+"}});
  s.dt = 5e-5;
  ParticleSet p;
  std::uint32_t id = 0;
  for (int k = 0; k < 5; ++k)  // the water: 14 x 14 x 5, every particle its own way
    for (int j = 0; j < 14; ++j)
      for (int i = 0; i < 14; ++i, ++id)
        p.add(id, {0.01 + dx * i, 0.01 + dx * j, 0.0105 + dx * k},
              {0.3 * std::sin(1.3 * id) + (periodic ? 1.0 : 0.0), 0.3 * std::cos(0.9 * id), 0.3 * std::cos(0.7 * id)});
  const std::uint32_t first = id;
  const int n = 4;
  auto at = [&](int i, int j, int k) { return first + static_cast<std::uint32_t>(i + n * (j + n * k)); };
  for (int k = 0; k < n; ++k)  // the jelly: 4³ bonded, falling in
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i, ++id) p.add(id, {0.12 + dx * i, 0.12 + dx * j, 0.16 + dx * k}, {0.0, 0.0, -1.0});
  std::vector<Bond> bonds;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        if (i + 1 < n) bonds.push_back({at(i, j, k), at(i + 1, j, k), dx});
        if (j + 1 < n) bonds.push_back({at(i, j, k), at(i, j + 1, k), dx});
        if (k + 1 < n) bonds.push_back({at(i, j, k), at(i, j, k + 1), dx});
      }
  return SpringMassSystem(s, p, bonds);
}

/// A water column 10 x ny x 14 spacings against the x = 0 wall collapsing along the floor of a
/// tank 30 spacings long, gravity ramped up over the first 50 steps, every particle with a small
/// velocity of its own (no symmetry to hide a wrong order).
inline models::SphSystem sph_dam_break(bool periodic) {
  using namespace models;
  const double dx = 0.01;
  const int ny = periodic ? 8 : 10;
  SphSettings s;
  s.spacing = dx;
  s.viscosity = 0.05;
  s.gravity = {0, 0, -9.81};
  s.gravity_ramp = 0.01;
  s.domain.box = {{0, 0, 0}, {0.3, dx * ny, 0.25}};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}, Wall{{0, 0, 0}, {1, 0, 0}, -1, "x-"},
             Wall{{0.3, 0, 0}, {-1, 0, 0}, -1, "x+"}};
  if (periodic)
    s.domain.periodic = {false, true, false};
  else
    s.walls.insert(s.walls.end(), {Wall{{0, 0, 0}, {0, 1, 0}, -1, "y-"}, Wall{{0, dx * ny, 0}, {0, -1, 0}, -1, "y+"}});
  s.dt = 2e-4;
  ParticleSet p;
  std::uint32_t id = 0;
  for (int k = 0; k < 14; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < 10; ++i, ++id)
        p.add(id, {dx * (i + 0.5), dx * (j + 0.5), dx * (k + 0.5)},
              {0.05 * std::sin(1.3 * id), 0.05 * std::cos(0.9 * id), 0.05 * std::cos(0.7 * id)});
  return SphSystem(s, p);
}

}  // namespace cascade::test
