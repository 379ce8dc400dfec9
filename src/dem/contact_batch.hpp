#pragma once
/// \file The sphere contact law over a batch of touching pairs, or of touching wall contacts,
/// one SIMD lane each (seed 001: structure-of-arrays inputs, a branch-free inner loop): the
/// batches here, the kernels in contact_batch.inl (once per SIMD target). The law is
/// contact_model.hpp's `evaluate` instantiated with each target's simd::Vec, the same source as
/// the scalar callers in dem_system.cpp (double): the results are the same bits on every target. Lane indices are
/// 32-bit (the gathers' index type). Only touching
/// contacts enter a batch (the scan tests the rest, cheaply: most wall candidates, and most
/// list entries, do not touch). Internal to src/dem.

#include <cmath>
#include <cstdint>

#include "cascade/core/simd_targets.hpp"
#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/contact_model.hpp"

namespace cascade::dem_detail {

inline constexpr int kContactBatch = 16;  // pairs per batch: 2 AVX-512 or 4 AVX2 vectors per value

/// A batch of touching pairs: what the scan knows (entry, owner i, partner j, d = x_j - x_i,
/// the partner's share slot), and what the law gives back.
struct ContactBatch {
  int count = 0;
  alignas(64) std::uint32_t entry[kContactBatch], i[kContactBatch], j[kContactBatch], share[kContactBatch];
  alignas(64) double d[3][kContactBatch], d2[kContactBatch];
  alignas(64) double linear_kn[kContactBatch];  // the linear law's k_n (a pow: outside the SIMD loop)
  // Out: the force and torque on i, the torque on j (j's force is -force), and with the energy
  // ledger the energy each contact dissipated.
  alignas(64) double force[3][kContactBatch], torque[3][kContactBatch], torque_b[3][kContactBatch];
  alignas(64) double dissipated[kContactBatch];
};

/// Where the kernel reads each side's state (gathered lane by lane, by particle index), the
/// pair's coefficients (by material pair) and the springs (by entry; advanced in place).
struct ContactSources {
  const double *vx, *vy, *vz, *wx, *wy, *wz, *radius, *inv_mass, *inv_inertia;
  const std::int32_t* material;
  const PairCoefficients* coefficients;  // [material a * stride + material b]
  std::int32_t stride;
  double* springs;  // 3 per list entry
};

// The coefficient table read lane by lane: field f of row r is double r * kCoefficientDoubles + f.
inline constexpr std::uint32_t kCoefficientDoubles = sizeof(PairCoefficients) / sizeof(double);
static_assert(sizeof(PairCoefficients) == kCoefficientDoubles * sizeof(double), "PairCoefficients holds doubles only");

/// A batch of touching wall contacts (a particle and a plane): the particle, the candidate (its
/// spring), the pair's coefficients (index into ContactSources::coefficients), the overlap, the
/// plane's outward normal.
struct WallBatch {
  int count = 0;
  alignas(64) std::uint32_t i[kContactBatch], candidate[kContactBatch], coefficients[kContactBatch];
  alignas(64) double overlap[kContactBatch], normal[3][kContactBatch];
  alignas(64) double linear_kn[kContactBatch];  // the linear law's k_n
  // Out: the force and torque on the particle, and with the energy ledger what it dissipated.
  alignas(64) double force[3][kContactBatch], torque[3][kContactBatch];
  alignas(64) double dissipated[kContactBatch];
};

/// What the integrator's loop reads and writes (kick.inl): the particle arrays, the positions
/// at the last rebuild, and the step's constants.
struct KickArrays {
  double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *fx, *fy, *fz, *tx, *ty, *tz;
  const double *inv_mass, *inv_inertia;
  const float *x0, *y0, *z0;
  std::size_t n;  ///< owned particles: the "none" value of the first-slot reductions
  double dt;
  const Box* domain;
  bool wrap[3];
  double period[3], inv_period[3], gravity[3];
  double max_speed;
};

}  // namespace cascade::dem_detail

namespace cascade {

/// The integrator's loop of one SIMD target (kick.inl, once per target).
template <simd::Target T>
struct KickKernels;

/// The batched contact law of one SIMD target (contact_batch.inl, once per target):
/// pairs(...) and walls(...) are contact_batch and wall_batch there; DemEngine calls the
/// active target's (contact_batch_targets.hpp).
template <simd::Target T>
struct ContactKernels;

}  // namespace cascade
