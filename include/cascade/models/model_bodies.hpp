#pragma once
/// \file The particle models' shared per-element bodies (CASCADE_HD): the symplectic Euler kick
/// and drift of kick_drift() and the Verlet list's move test, one call per particle, for the CPU
/// loops, the GPU launches (src/gpu/cuda/) and the gpu-host tests alike. C++17: nvcc compiles it.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cascade/core/hd.hpp"

namespace cascade::models {

/// A particle set's arrays (ParticleSet) as plain pointers, host or device.
struct ParticleArrays {
  double *x, *y, *z, *vx, *vy, *vz, *ax, *ay, *az;
};

/// kick_drift()'s constants for a domain: the range test (∓largest on periodic axes, which
/// wrap instead), the periods and the speed limit.
struct KickDriftConstants {
  double dt;
  double lo[3], hi[3], length[3], start[3];
  bool periodic[3];
  double limit2;
};

/// Particle i's step: v += a dt, x += v dt (wrapped on periodic axes); true when it left the
/// domain, is not finite, or is faster than the limit.
[[gnu::always_inline]] CASCADE_HD inline bool kick_drift_particle(std::size_t i, const ParticleArrays& p,
                                                                  const KickDriftConstants& k) {
  double* pos[3] = {p.x, p.y, p.z};
  double* vel[3] = {p.vx, p.vy, p.vz};
  const double* acc[3] = {p.ax, p.ay, p.az};
  bool wrong = false;
  double v2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double v = vel[a][i] + acc[a][i] * k.dt;
    double x = pos[a][i] + v * k.dt;
    if (k.periodic[a]) x -= k.length[a] * std::floor((x - k.start[a]) / k.length[a]);
    vel[a][i] = v;
    pos[a][i] = x;
    v2 += v * v;
    wrong |= !(x >= k.lo[a] && x <= k.hi[a]);  // also catches NaN
  }
  wrong |= !(v2 <= k.limit2);
  return wrong;
}

/// The squared move of particle i since the list was built (minimum image where period > 0):
/// VerletList::moved's per-particle term.
[[gnu::always_inline]] CASCADE_HD inline double moved2(std::size_t i, const double* const now[3],
                                                       const double* const ref[3], const double period[3]) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    double d = now[a][i] - ref[a][i];
    if (period[a] > 0) d -= period[a] * std::nearbyint(d / period[a]);
    d2 += d * d;
  }
  return d2;
}

}  // namespace cascade::models
