#pragma once
/// \file The spring-mass step as per-element bodies (CASCADE_HD), one call per particle: what one
/// GPU thread does (src/gpu/cuda/device_spring_mass.cu), what SpringMassSystem's own loops run,
/// and what the gpu-host tests run through core/host_launch.hpp. One step, after the list:
///   1. kick_drift_particle(i)    (model_bodies.hpp) symplectic Euler, the domain check
///   2. moved2(i)                 the move since the list (the rebuild test)
///   3. spring_mass_own(i)        gravity, the walls, the soft-body bonds: a[i]
///   4. spring_mass_contacts(i)   collideSpheres over i's Verlet row, in the row's order, added
///                                to a[i] (every pair from both sides: no atomics)
/// The CPU's contact loop runs the same law (spring_mass_law.inl) eight particles side by side,
/// summing each particle's row in the same order: the same bits. C++17: nvcc compiles it.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cascade/core/hd.hpp"
#include "cascade/core/simd.hpp"
#include "cascade/core/wall.hpp"
#include "cascade/models/model_bodies.hpp"

namespace cascade {
#include "cascade/models/spring_mass_law.inl"
}  // namespace cascade

namespace cascade::models {

/// What the bodies read and write: the particles, the full Verlet list (CSR by slot), the walls,
/// the bonds (CSR by id, both directions; slot_of_id maps them to slots) and the law.
struct SpringMassView {
  std::uint32_t n = 0;        ///< particles (ids 0 .. n-1)
  std::uint32_t entries = 0;  ///< list entries
  ParticleArrays p;
  const std::uint32_t* id;
  const std::uint32_t *row_begin, *partner;
  const double *x0, *y0, *z0;  ///< positions at the last list build
  const PlaneWall* walls;
  std::uint32_t wall_count;
  const std::uint32_t *slot_of_id, *bond_begin, *bond_partner;
  const double* bond_rest;
  spring_mass::PairLaw law;
  double inv_mass, radius, bond_stiffness, bond_damping;
  double gravity[3];
  double period[3], inv_period[3];  ///< > 0 on periodic axes; 0 elsewhere
  bool periodic;                    ///< some axis is
};

/// Step 3 for particle i: a[i] = g + (walls + bonds) / m. A wall acts as a particle at rest
/// touching at distance r (the same law, normal −n_w); a bond is a damped spring along it.
[[gnu::always_inline]] CASCADE_HD inline void spring_mass_own(std::size_t i, const SpringMassView& s) {
  const ParticleArrays& p = s.p;
  double f[3] = {0, 0, 0};
  const double v[3] = {p.vx[i], p.vy[i], p.vz[i]};
  const double k = s.law.k, c = s.law.c, kt = s.law.kt, r = s.radius;
  for (std::uint32_t w = 0; w < s.wall_count; ++w) {
    const PlaneWall& wall = s.walls[w];
    const double d = (p.x[i] - wall.point[0]) * wall.normal[0] + (p.y[i] - wall.point[1]) * wall.normal[1] +
                     (p.z[i] - wall.point[2]) * wall.normal[2];
    if (d >= r) continue;
    const double vn = v[0] * wall.normal[0] + v[1] * wall.normal[1] + v[2] * wall.normal[2];
    for (int a = 0; a < 3; ++a) f[a] += k * (r - d) * wall.normal[a] - c * v[a] - kt * (v[a] - vn * wall.normal[a]);
  }
  const std::uint32_t me = s.id[i];
  for (std::uint32_t q = s.bond_begin[me]; q < s.bond_begin[me + 1]; ++q) {
    const std::uint32_t j = s.slot_of_id[s.bond_partner[q]];
    double d[3] = {p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};
    for (int a = 0; a < 3; ++a)
      if (s.period[a] > 0) d[a] -= s.period[a] * std::nearbyint(d[a] / s.period[a]);
    const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(dist > 0)) continue;
    const double dv[3] = {p.vx[j] - v[0], p.vy[j] - v[1], p.vz[j] - v[2]};
    const double dvd = dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2];
    const double t = (s.bond_stiffness * (dist - s.bond_rest[q]) + s.bond_damping * dvd / dist) / dist;
    for (int a = 0; a < 3; ++a) f[a] += t * d[a];
  }
  p.ax[i] = s.gravity[0] + f[0] * s.inv_mass, p.ay[i] = s.gravity[1] + f[1] * s.inv_mass;
  p.az[i] = s.gravity[2] + f[2] * s.inv_mass;
}

/// Step 4 for particle i: the contacts of its row, summed in the row's order, added to a[i].
[[gnu::always_inline]] CASCADE_HD inline void spring_mass_contacts(std::size_t i, const SpringMassView& s) {
  const ParticleArrays& p = s.p;
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i], vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (std::uint32_t q = s.row_begin[i]; q < s.row_begin[i + 1]; ++q) {
    const std::uint32_t j = s.partner[q];
    double dx = p.x[j] - xi, dy = p.y[j] - yi, dz = p.z[j] - zi;
    if (s.periodic) spring_mass::minimum_image(dx, dy, dz, s.period, s.inv_period);
    const spring_mass::Gap<double> g = spring_mass::gap(dx, dy, dz, s.law);
    if (!g.touching) continue;
    const spring_mass::Push<double> f =
        spring_mass::collide_spheres(dx, dy, dz, g, p.vx[j] - vxi, p.vy[j] - vyi, p.vz[j] - vzi, s.law);
    sx = sx + f.x, sy = sy + f.y, sz = sz + f.z;
  }
  p.ax[i] += sx * s.inv_mass, p.ay[i] += sy * s.inv_mass, p.az[i] += sz * s.inv_mass;
}

}  // namespace cascade::models
