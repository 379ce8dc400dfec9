#pragma once
/// \file The sphere DEM step as per-element bodies (CASCADE_HD), one call per list entry or per
/// particle: what one GPU thread does (src/gpu/cuda/device_dem.cu), what the CPU's pairs
/// strategy runs in its parallel loops (src/dem/dem_forces.cpp), and what the gpu-host tests
/// run through core/host_launch.hpp against the CPU step. One step, after the neighbour list:
///   1. kick:   kick_particle(i)  the last step's second half kick, this one's first half kick
///                                and drift (velocity Verlet), and the move since the list
///   2. pairs:  pair_entry(k)     the contact law on list entry k (the pair of owner i and
///                                partner j > i by id): both sides' force and torque into the
///                                entry's 12 doubles, its spring advanced or released
///   3. sums:   particle_sums(i)  particle i's walls, then its row's entries (ascending partner
///                                id), then the entries it is the partner of (ascending owner
///                                id): the CPU's order, so the forces are its bits
/// The law is contact_model.hpp's evaluate<double>, the one the CPU's scalar and SIMD loops
/// run. Nothing here allocates, throws or uses the standard library beyond <cmath>. C++17:
/// nvcc compiles it.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cascade/core/hd.hpp"
#include "cascade/core/wall.hpp"
#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/contact_model.hpp"

namespace cascade::dem {

/// A list entry's partner slot carries this bit when the spatial strategy has seen its spring
/// set (dem_system_detail.hpp's kSpringSet); the bodies mask it off.
inline constexpr std::uint32_t kPartnerBits = 0x7fffffffu;

/// The particles' structure of arrays (owned slots only: no ghosts). Plain pointers, host or
/// device alike.
struct ParticleState {
  double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *fx, *fy, *fz, *tx, *ty, *tz;
  const double *radius, *inv_mass, *inv_inertia;
  const std::int32_t* material;
  const float *x0, *y0, *z0;  ///< positions at the last list build (the move test)
};

/// What one step's bodies read and write: the particles, the half neighbour list in CSR form
/// with its reverse, the wall candidates, and the law.
struct StepView {
  std::uint32_t n = 0;        ///< particles
  std::uint32_t entries = 0;  ///< list entries
  ParticleState p;
  // The half list: row i holds the partners j of higher id (ascending), owner[k] is entry k's row;
  // the reverse rows the entries where i is the partner (ascending owner id).
  const std::uint32_t *row_begin, *partner, *owner, *rev_begin, *rev;
  double* spring;  ///< 3 per entry: the tangential spring as the owner sees it
  double* entry;   ///< 12 per entry: owner's force and torque, partner's force and torque
  double* entry_dissipated;  ///< per entry, with the energy ledger (else unused)
  double* dissipated;        ///< per particle, with the energy ledger (else unused)
  const std::uint32_t *wall_begin, *wall;  ///< wall candidates in CSR by slot
  double* wall_spring;                     ///< 3 per wall candidate
  const PlaneWall* walls;
  std::uint32_t wall_count;
  const std::uint32_t* id;            ///< the slots' ids (a backend's list rebuild orders by them)
  const std::uint8_t* wall_active;    ///< per wall: 0 once taken out (the rebuild's candidates)
  const PairCoefficients* coefficients;  ///< [material a * columns + material b]
  std::int32_t columns;
  ContactLaw law;
  LinearStiffness linear;
  double dt;
  double range;  ///< how far apart surfaces still interact (liquid bridges, JKR necks)
  bool wrap;     ///< some axis is periodic: the minimum image
  double period[3], inv_period[3];  ///< on periodic axes; 0 elsewhere
};

/// The integrator's constants: what kick.inl's loop computes once before its particles.
struct KickConstants {
  double dt, half;
  double gh[3];    ///< gravity · dt / 2
  double limit2;   ///< max_speed²
  double lo[3], hi[3];  ///< the domain; ∓largest on periodic axes (they wrap instead)
  double length[3], inv_length[3], start[3];
  bool wrap[3];
};

/// The constants of a step of dt in the box [lo, hi] (wrap: the periodic axes, whose period and
/// inverse period are given), under gravity g, with the speed limit max_speed.
inline KickConstants kick_constants(double dt, const double* lo, const double* hi, const bool* wrap,
                                    const double* period, const double* inv_period, const double* g,
                                    double max_speed) {
  KickConstants k;
  k.dt = dt, k.half = 0.5 * dt;
  constexpr double kLargest = 1.7976931348623157e308;
  for (int c = 0; c < 3; ++c) {
    // Periodic axes never fail the range test; their coordinates wrap instead.
    k.lo[c] = wrap[c] ? -kLargest : lo[c];
    k.hi[c] = wrap[c] ? kLargest : hi[c];
    k.length[c] = period[c], k.inv_length[c] = inv_period[c], k.start[c] = lo[c];
    k.wrap[c] = wrap[c];
    k.gh[c] = g[c] * k.half;
  }
  k.limit2 = max_speed * max_speed;
  return k;
}

/// What a particle's kick tells the step: it blew up (NaN, or faster than max_speed: it keeps
/// that velocity, which the error reports), it left the domain, and its squared move since
/// the list was built (the rebuild test; NaN counts as no move, as std::max keeps the old).
struct KickOutcome {
  bool stop, outside;
  double move2;
};

/// One axis of the drift: the coordinate c (wrapped on a periodic axis) and its move d since the
/// last rebuild from c0 (minimum image).
struct Drifted {
  double c, d;
};
template <bool kWrap>
[[gnu::always_inline]] CASCADE_HD inline Drifted drift(double c, double c0, const KickConstants& k, int a) {
  Drifted out{c, c - c0};
  if constexpr (kWrap) {
    const double wrapped = c - k.length[a] * std::floor((c - k.start[a]) * k.inv_length[a]);
    double dw = wrapped - c0;
    dw -= k.length[a] * std::nearbyint(dw * k.inv_length[a]);
    out.c = k.wrap[a] ? wrapped : c;
    out.d = k.wrap[a] ? dw : out.d;
  }
  return out;
}

/// Step 1 for particle i: with kSecondHalf the previous step's second half kick, with kFirstHalf
/// this step's first half kick and drift (its forces and torques then zeroed for the next sum).
/// kick.inl's scalar loop is this body; its lanes do the same expressions in the same order.
template <bool kSecondHalf, bool kFirstHalf, bool kWrap>
[[gnu::always_inline]] CASCADE_HD inline KickOutcome kick_particle(std::size_t i, const ParticleState& s,
                                                                   const KickConstants& k) {
  const double im = s.inv_mass[i] * k.half, ii = s.inv_inertia[i] * k.half;
  double ux = s.vx[i], uy = s.vy[i], uz = s.vz[i], sx = s.wx[i], sy = s.wy[i], sz = s.wz[i];
  KickOutcome out{false, false, 0.0};
  if constexpr (kSecondHalf) {
    ux += s.fx[i] * im + k.gh[0], uy += s.fy[i] * im + k.gh[1], uz += s.fz[i] * im + k.gh[2];
    sx += s.tx[i] * ii, sy += s.ty[i] * ii, sz += s.tz[i] * ii;
    const double v2 = ux * ux + uy * uy + uz * uz, w2 = sx * sx + sy * sy + sz * sz;
    constexpr double kLargest = 1.7976931348623157e308;
    out.stop = !(v2 <= k.limit2) || !(w2 <= kLargest);
  }
  if constexpr (kFirstHalf) {
    const bool stop = out.stop;
    const double kx = ux + s.fx[i] * im + k.gh[0], ky = uy + s.fy[i] * im + k.gh[1], kz = uz + s.fz[i] * im + k.gh[2];
    const double qx = sx + s.tx[i] * ii, qy = sy + s.ty[i] * ii, qz = sz + s.tz[i] * ii;
    ux = stop ? ux : kx, uy = stop ? uy : ky, uz = stop ? uz : kz;
    sx = stop ? sx : qx, sy = stop ? sy : qy, sz = stop ? sz : qz;
    // No local arrays: in an `omp simd` loop (kick.inl's) each would become an array per lane,
    // which GCC 12 does not vectorise.
    const Drifted dx = drift<kWrap>(s.x[i] + kx * k.dt, double(s.x0[i]), k, 0);
    const Drifted dy = drift<kWrap>(s.y[i] + ky * k.dt, double(s.y0[i]), k, 1);
    const Drifted dz = drift<kWrap>(s.z[i] + kz * k.dt, double(s.z0[i]), k, 2);
    // The range test also catches NaN.
    const bool out_of = !(dx.c >= k.lo[0] && dx.c <= k.hi[0]) || !(dy.c >= k.lo[1] && dy.c <= k.hi[1]) ||
                        !(dz.c >= k.lo[2] && dz.c <= k.hi[2]);
    out.outside = out_of && !stop;
    out.move2 = dx.d * dx.d + dy.d * dy.d + dz.d * dz.d;
    s.x[i] = stop ? s.x[i] : dx.c, s.y[i] = stop ? s.y[i] : dy.c, s.z[i] = stop ? s.z[i] : dz.c;
  }
  s.vx[i] = ux, s.vy[i] = uy, s.vz[i] = uz, s.wx[i] = sx, s.wy[i] = sy, s.wz[i] = sz;
  if constexpr (kFirstHalf) s.fx[i] = s.fy[i] = s.fz[i] = s.tx[i] = s.ty[i] = s.tz[i] = 0.0;
  return out;
}

/// The scalar law on a contact point with spring `xi` (advanced in place), all extras on (a pair
/// without them keeps the bits of the law without), the linear law's k_n from the pair
/// (linear_normal_stiffness): what every sphere contact outside the SIMD batches evaluates —
/// these bodies, the contact records, the sphere–body contacts (dem_system_detail.hpp).
template <bool kLedger>
[[gnu::always_inline]] CASCADE_HD inline contact::ContactForces<double> contact_force(
    ContactLaw law, const LinearStiffness& linear, const PairCoefficients& pc, contact::ContactPoint<double> in,
    double* xi, double dt) {
  const contact::Coefficients<double> c = contact::Coefficients<double>::of(pc);
  const contact::Lanes3<double> spring{xi[0], xi[1], xi[2]};
  const double ratio = linear.tangential_ratio;
  constexpr ContactLaw kHertz = ContactLaw::kHertzMindlin, kLinear = ContactLaw::kLinear;
  contact::ContactForces<double> out;
  if (law == kHertz) {
    in.linear_kn = 0.0;
    out = contact::evaluate<kHertz, true, kLedger>(in, c, ratio, dt, spring);
  } else {
    in.linear_kn = linear_normal_stiffness(linear, pc, in.r_star, in.m_star);
    out = contact::evaluate<kLinear, true, kLedger>(in, c, ratio, dt, spring);
  }
  xi[0] = out.spring.x, xi[1] = out.spring.y, xi[2] = out.spring.z;
  return out;
}

/// Step 2 for list entry k: the pair within reach (touching, or within a bridge's range) gets
/// the law, both sides' force and torque into entry[12 k ...] (the partner's force exactly the
/// negative); one out of reach gets zeros and its spring released.
template <bool kLedger>
[[gnu::always_inline]] CASCADE_HD inline void pair_entry(std::size_t k, const StepView& s) {
  const ParticleState& p = s.p;
  const std::uint32_t i = s.owner[k], j = s.partner[k] & kPartnerBits;
  double d[3] = {p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};
  if (s.wrap)
    for (int a = 0; a < 3; ++a) d[a] -= s.period[a] * std::nearbyint(d[a] * s.inv_period[a]);
  const double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const double reach = p.radius[i] + p.radius[j] + s.range;
  double* r = s.entry + 12 * k;
  double* xi = s.spring + 3 * k;
  if (!(d2 < reach * reach)) {
    for (int a = 0; a < 12; ++a) r[a] = 0.0;
    xi[0] = xi[1] = xi[2] = 0.0;
    if constexpr (kLedger) s.entry_dissipated[k] = 0.0;
    return;
  }
  const contact::ContactPoint<double> in = contact::sphere_pair<double>(
      {d[0], d[1], d[2]}, d2, {p.vx[i], p.vy[i], p.vz[i]}, {p.wx[i], p.wy[i], p.wz[i]}, p.radius[i], p.inv_mass[i],
      p.inv_inertia[i], {p.vx[j], p.vy[j], p.vz[j]}, {p.wx[j], p.wy[j], p.wz[j]}, p.radius[j], p.inv_mass[j],
      p.inv_inertia[j]);
  const PairCoefficients& pc = s.coefficients[p.material[i] * s.columns + p.material[j]];
  const auto out = contact_force<kLedger>(s.law, s.linear, pc, in, xi, s.dt);
  const double f[3] = {out.force.x, out.force.y, out.force.z};
  const double ta[3] = {out.torque_a.x, out.torque_a.y, out.torque_a.z};
  const double tb[3] = {out.torque_b.x, out.torque_b.y, out.torque_b.z};
  for (int a = 0; a < 3; ++a) r[a] = f[a], r[3 + a] = ta[a], r[6 + a] = -f[a], r[9 + a] = tb[a];
  if constexpr (kLedger) s.entry_dissipated[k] = out.dissipated;
}

/// Step 3 for particle i: its force and torque (without gravity: the kick adds it) — its wall
/// candidates (the law on those within reach, the springs of the others released), then its
/// row's entries, then the entries it is the partner of; with the ledger what they dissipated,
/// in the same order.
template <bool kLedger>
[[gnu::always_inline]] CASCADE_HD inline void particle_sums(std::size_t i, const StepView& s) {
  const ParticleState& p = s.p;
  double f[3] = {0.0, 0.0, 0.0}, t[3] = {0.0, 0.0, 0.0};
  double lost = 0.0;
  const double ri = p.radius[i];
  for (std::uint32_t q = s.wall_begin[i]; q < s.wall_begin[i + 1]; ++q) {
    const PlaneWall& w = s.walls[s.wall[q]];
    const double rel[3] = {p.x[i] - w.point[0], p.y[i] - w.point[1], p.z[i] - w.point[2]};
    const double dist = rel[0] * w.normal[0] + rel[1] * w.normal[1] + rel[2] * w.normal[2];
    double* xi = s.wall_spring + 3 * std::size_t{q};
    const double overlap = ri - dist;
    if (!(overlap > -s.range)) {
      xi[0] = xi[1] = xi[2] = 0.0;
      continue;
    }
    const contact::ContactPoint<double> in = contact::sphere_on_fixed<double>(
        overlap, {w.normal[0], w.normal[1], w.normal[2]}, {p.vx[i], p.vy[i], p.vz[i]}, {p.wx[i], p.wy[i], p.wz[i]}, ri,
        p.inv_mass[i], p.inv_inertia[i]);
    const auto out =
        contact_force<kLedger>(s.law, s.linear, s.coefficients[p.material[i] * s.columns + w.column], in, xi, s.dt);
    f[0] += out.force.x, f[1] += out.force.y, f[2] += out.force.z;
    t[0] += out.torque_a.x, t[1] += out.torque_a.y, t[2] += out.torque_a.z;
    if constexpr (kLedger) lost += out.dissipated;
  }
  for (std::uint32_t k = s.row_begin[i]; k < s.row_begin[i + 1]; ++k) {
    const double* r = s.entry + 12 * std::size_t{k};
    for (int a = 0; a < 3; ++a) f[a] += r[a], t[a] += r[3 + a];
    if constexpr (kLedger) lost += s.entry_dissipated[k];
  }
  for (std::uint32_t q = s.rev_begin[i]; q < s.rev_begin[i + 1]; ++q) {
    const double* r = s.entry + 12 * std::size_t{s.rev[q]} + 6;
    for (int a = 0; a < 3; ++a) f[a] += r[a], t[a] += r[3 + a];
  }
  p.fx[i] = f[0], p.fy[i] = f[1], p.fz[i] = f[2];
  p.tx[i] = t[0], p.ty[i] = t[1], p.tz[i] = t[2];
  if constexpr (kLedger) s.dissipated[i] = lost;
}

}  // namespace cascade::dem
