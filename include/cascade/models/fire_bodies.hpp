#pragma once
/// \file Seed 000's non-interacting fire as per-element bodies (CASCADE_HD), one call per
/// particle: what FireSystem::step's own loop runs, what one GPU thread does
/// (src/gpu/cuda/device_fire.cu) and what the gpu-host tests run through core/host_launch.hpp.
/// One step:
///   1. fire_move(i)   buoyancy, the air's velocity, the exact exponential updates of T and v
///   2. fire_fate(i)   whether the particle lives on (inside the domain, younger than its
///                     lifetime) and whether it is finite
///   3. the living particles kept in their order (a compaction), the births appended (on the
///      host: the emitters' random streams), every 16 steps the sort into grid order.
/// C++17: nvcc compiles it. The air's curl noise takes cos, whose last bit CUDA's and glibc's may
/// not share (the host emulation is the CPU's bits).

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cascade/core/hd.hpp"
#include "cascade/models/model_bodies.hpp"

namespace cascade::models {

/// One curl-noise mode of the air: its velocity a cos(k · x + phase).
struct FireMode {
  double k[3], a[3], phase;
};

/// An air velocity on the nodes of a regular grid (VelocityField's numbers), sampled trilinearly.
struct FieldView {
  double origin[3];
  double spacing;
  std::size_t nodes[3];
  const double* u;  ///< node (i, j, k)'s three components at 3 (i + nodes[0] (j + nodes[1] k))
};

/// The field at x, zero outside it (VelocityField::sample).
CASCADE_HD inline void sample_field(const FieldView& f, const double x[3], double out[3]) {
  out[0] = out[1] = out[2] = 0.0;
  double t[3];
  std::size_t c[3];
  for (int a = 0; a < 3; ++a) {
    const double s = (x[a] - f.origin[a]) / f.spacing;
    if (!(s >= 0) || f.nodes[a] < 2 || s > double(f.nodes[a] - 1)) return;
    const std::size_t at = static_cast<std::size_t>(s), top = f.nodes[a] - 2;
    c[a] = at < top ? at : top;
    t[a] = s - double(c[a]);
  }
  for (int corner = 0; corner < 8; ++corner) {
    double w = 1;
    std::size_t id[3];
    for (int a = 0; a < 3; ++a) {
      const int bit = (corner >> a) & 1;
      w *= bit ? t[a] : 1 - t[a];
      id[a] = c[a] + std::size_t(bit);
    }
    const double* v = f.u + 3 * (id[0] + f.nodes[0] * (id[1] + f.nodes[1] * id[2]));
    for (int a = 0; a < 3; ++a) out[a] += w * v[a];
  }
}

/// What the bodies read and write: the particles (their ids move with them), temperature, age
/// and lifetime; the air (wind, the modes, an optional field); a step's constants.
struct FireView {
  std::uint32_t n = 0;
  ParticleArrays p;
  std::uint32_t* id;
  double *temperature, *age, *lifetime;
  const FireMode* modes;
  std::uint32_t mode_count;  ///< 0 without turbulence
  const FieldView* field;    ///< nullptr: none
  double wind[3];
  double dt, g, up[3];                 ///< |gravity| and the unit vector against it
  double ambient, cool, relax, tau;    ///< T_a, exp(−k dt), exp(−dt/τ), τ
  double lo[3], hi[3];                 ///< the domain: a particle outside it dies
};

/// The air's velocity at x: wind, the field, the curl noise (FireSystem::air_velocity).
CASCADE_HD inline void fire_air_velocity(const FireView& v, const double x[3], double u[3]) {
  u[0] = v.wind[0], u[1] = v.wind[1], u[2] = v.wind[2];
  if (v.field) {
    double f[3];
    sample_field(*v.field, x, f);
    for (int a = 0; a < 3; ++a) u[a] += f[a];
  }
  for (std::uint32_t m = 0; m < v.mode_count; ++m) {
    const FireMode& mode = v.modes[m];
    const double c = std::cos(mode.k[0] * x[0] + mode.k[1] * x[1] + mode.k[2] * x[2] + mode.phase);
    for (int a = 0; a < 3; ++a) u[a] += mode.a[a] * c;
  }
}

/// Step 1 for particle i: over the step, with the buoyancy b and the air velocity u held, T − T_a
/// decays by exp(−k dt) and v relaxes to u + τ b by exp(−dt/τ); x moves by the trapezoid of the
/// two velocities.
[[gnu::always_inline]] CASCADE_HD inline void fire_move(std::size_t i, const FireView& v) {
  const ParticleArrays& p = v.p;
  const double buoyancy = v.g * (v.temperature[i] - v.ambient) / v.ambient;
  const double x[3] = {p.x[i], p.y[i], p.z[i]};
  double u[3];
  fire_air_velocity(v, x, u);
  double* pos[3] = {p.x, p.y, p.z};
  double* vel[3] = {p.vx, p.vy, p.vz};
  for (int a = 0; a < 3; ++a) {
    const double target = u[a] + v.tau * buoyancy * v.up[a];
    const double v0 = vel[a][i], v1 = target + (v0 - target) * v.relax;
    pos[a][i] += 0.5 * v.dt * (v0 + v1);
    vel[a][i] = v1;
  }
  p.ax[i] = buoyancy * v.up[0], p.ay[i] = buoyancy * v.up[1], p.az[i] = buoyancy * v.up[2];
  v.temperature[i] = v.ambient + (v.temperature[i] - v.ambient) * v.cool;
  v.age[i] += v.dt;
}

/// Step 2 for particle i, after step 1: whether it lives on, and whether it is finite (a
/// particle that is not stops the run).
struct FireFate {
  bool keep, finite;
};
CASCADE_HD inline FireFate fire_fate(std::size_t i, const FireView& v) {
  const double x[3] = {v.p.x[i], v.p.y[i], v.p.z[i]};
  bool inside = true;
  for (int a = 0; a < 3; ++a) inside = inside && x[a] >= v.lo[a] && x[a] <= v.hi[a];
  const bool finite = std::isfinite(x[0] + x[1] + x[2]);
  return {finite && inside && v.age[i] < v.lifetime[i], finite};
}

}  // namespace cascade::models
