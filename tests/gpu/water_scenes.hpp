#pragma once
// The spring-mass scenes the step backends are checked on (tests/gpu): water splashing in a box
// (walled, or periodic across x and y over a floor) with a jelly cube of bonded particles falling
// into it.
#include <cmath>
#include <cstdint>
#include <vector>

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

}  // namespace cascade::test
