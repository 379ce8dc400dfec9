#pragma once
// The stirred box of the energy tests (tests/dem/test_wall_motion.cpp, test_energy_ledger.cpp):
// 200 beads of radius 4 mm in two layers on the floor of a closed 10 cm box of plane walls, a
// vertical paddle (8 cm wide, 2 cm high, its lower edge 2 mm up) turning at 8 rad/s about the
// vertical axis; dt 2e-5 s, gravity 9.81 m/s². The paddle is body 0 of the bodies, id 200.

#include <array>
#include <cstdint>
#include <utility>

#include "cascade/world/world.hpp"

namespace cascade::testing {

/// `first_z`: the lower layer's centres' height, `layer_gap` between the layers' centres.
inline WorldDef paddle_in_a_box(const Material& bead, double first_z, double layer_gap, bool energy_ledger) {
  const double r = 0.004, dt = 2e-5, half = 0.05;
  WorldDef def;
  def.spheres.dt = dt;
  def.spheres.gravity = {0, 0, -9.81};
  def.spheres.materials = {bead};
  def.spheres.domain = {{-half, -half, 0}, {half, half, 0.1}};
  def.spheres.energy_ledger = energy_ledger;
  const std::array<std::pair<Vec3, Vec3>, 5> sides{{{{-half, 0, 0}, {1, 0, 0}}, {{half, 0, 0}, {-1, 0, 0}},
                                                    {{0, -half, 0}, {0, 1, 0}}, {{0, half, 0}, {0, -1, 0}},
                                                    {{0, 0, 0}, {0, 0, 1}}}};
  for (const auto& [point, normal] : sides) def.spheres.walls.push_back(Wall{point, normal, -1, "box"});
  std::uint32_t id = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 2; ++k)
        def.particles.add(id++, r, bead, 0, {-0.045 + 0.01 * i, -0.045 + 0.01 * j, first_z + layer_gap * k}, {0, 0, 0},
                          {0, 0, 0});
  def.bodies.dt = dt;
  def.bodies.gravity = def.spheres.gravity;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  WallMotion spin;
  spin.angular_velocity = {0, 0, 8.0};
  spin.axis_point = {0, 0, 0};
  def.bodies.wall_motions = {{id, spin}};
  const geometry::TriangleMesh paddle{{{-0.04, 0.0005, 0.002}, {0.04, 0.0005, 0.002}, {0.04, 0.0005, 0.022},
                                       {-0.04, 0.0005, 0.022}},
                                      {{0, 1, 2}, {0, 2, 3}}};
  def.shapes = {MeshShape::boundary("paddle", paddle, 0)};
  def.rigid_bodies.add(id, def.shapes[0], 0, &def.bodies.materials[0], 0, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  return def;
}

}  // namespace cascade::testing
