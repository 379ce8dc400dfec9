#pragma once
/// \file The weakly compressible SPH step as per-element bodies (CASCADE_HD), one call per
/// particle: what one GPU thread does (src/gpu/cuda/device_sph.cu) and what the gpu-host tests
/// run through core/host_launch.hpp. One step, after the kick (model_bodies.hpp) and the lists:
///   1. sph_density(i)        ρ_i = m σ (1 + Σ W/σ over the fluid row + over the wall row), Tait's p_i
///   2. sph_wall_pressure(q)  boundary particle q's pressure from the fluid (Adami et al. 2012)
///   3. sph_acceleration(i)   pressure gradient and viscosity over both rows, plus gravity
/// Each sum over a row is the CPU's (sph_kernels.inl): entry k in lane k mod 8 of eight partial
/// sums, closed by simd::Vec8's reduce_add tree, with the pair terms of sph_law.inl. The CPU adds
/// +0.0 for the lanes outside the support and past the row's end; a lane sum starts at +0.0 and so
/// is never −0.0, which makes those additions exact no-ops that the bodies leave out. With every
/// position finite (the kick checks it) the bits are the CPU's. C++17: nvcc compiles it.
/// The rebuild's bodies follow: each fluid slot's wall row (its transpose: core/csr_bodies.hpp).

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cascade/core/hd.hpp"
#include "cascade/core/simd.hpp"
#include "cascade/grid/grid_bodies.hpp"
#include "cascade/models/model_bodies.hpp"

namespace cascade {
#include "cascade/models/sph_law.inl"
}  // namespace cascade

namespace cascade::models {

/// What the bodies read and write: the fluid (in grid order) with its full Verlet rows, its
/// densities and pressures; the walls' boundary particles (fixed, in their own grid's order) with
/// that grid, the fluid → wall rows (fb) and their transpose (bf), and the walls' pressures.
struct SphView {
  std::uint32_t n = 0;        ///< fluid particles
  std::uint32_t entries = 0;  ///< fluid list entries
  ParticleArrays p;
  const std::uint32_t* id;
  const std::uint32_t *row_begin, *partner;
  const double *x0, *y0, *z0;  ///< positions at the last list build
  double *rho, *pressure, *p_over_rho2;
  std::uint32_t nb = 0;            ///< boundary particles
  std::uint32_t wall_entries = 0;  ///< fluid → wall entries (= wall → fluid entries)
  const double *bx, *by, *bz;
  gpu::GridLayout b_layout;        ///< the boundary particles' grid (cells of h + skin)
  std::uint32_t b_cells = 0;
  const std::uint32_t *b_first, *b_last;
  const std::uint32_t *fb_begin, *fb_index, *bf_begin, *bf_index;
  double *b_pressure, *b_rho, *b_p_over_rho2;
  sph::PairLaw law;
  double m_sigma;      ///< m σ: ρ = m σ Σ W/σ
  double rest_density, eos_b;
  double accel_scale;  ///< −20 σ m / h²
  double wall_reach;   ///< h + skin: the wall rows' reach at a rebuild
  double period[3], inv_period[3];  ///< > 0 on periodic axes; 0 elsewhere
};

/// Tait's equation of state, negative pressures cut to 0 (against the tensile instability):
/// max(0, B ((ρ/ρ0)⁷ − 1)), as std::max(0.0, ·) orders it.
CASCADE_HD inline double sph_tait(double rho, double rest_density, double eos_b) {
  const double r = rho / rest_density, r2 = r * r, r3 = r2 * r;
  const double p = eos_b * (r3 * r3 * r - 1.0);
  return 0.0 < p ? p : 0.0;
}

/// A boundary particle's state from its sums over the fluid (Adami et al. 2012, eq. 27): the
/// Shepard-interpolated pressure plus the head, cut at 0; its density by the inverse Tait
/// equation (ρ0 for an incompressible solver); p / ρ².
CASCADE_HD inline void sph_wall_state(double w_sum, double p_sum, double head_sum, double rest_density, double eos_b,
                                      bool incompressible, double& pressure, double& rho, double& p_over_rho2) {
  double pb = 0.0;
  if (w_sum > 0) {
    const double e = (p_sum + head_sum) / w_sum;
    pb = 0.0 < e ? e : 0.0;
  }
  pressure = pb;
  rho = incompressible ? rest_density : rest_density * std::pow(pb / eos_b + 1.0, 1.0 / 7.0);
  p_over_rho2 = pb / (rho * rho);
}

/// Eight partial sums as the CPU's simd::Vec8 holds them, and their reduce_add tree.
struct Lanes8 {
  double s[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  [[nodiscard]] CASCADE_HD double total() const { return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])); }
};

/// f(partner, lane, dx, dy, dz, r2) for the row's entries within the support (r² < h²), each
/// with its lane (entry mod 8); d = x_j − x_i at the minimum image, the CPU's Separation.
template <class F>
[[gnu::always_inline]] CASCADE_HD inline void sph_row(const SphView& s, double xi, double yi, double zi, const double* xs,
                                                      const double* ys, const double* zs, const std::uint32_t* row,
                                                      std::uint32_t count, F&& f) {
  for (std::uint32_t k0 = 0; k0 < count; k0 += 8)
    for (std::uint32_t lane = 0; lane < 8; ++lane) {
      const std::uint32_t k = k0 + lane;
      if (k >= count) break;
      const std::uint32_t j = row[k];
      double d[3] = {xs[j] - xi, ys[j] - yi, zs[j] - zi};
      for (int a = 0; a < 3; ++a)
        if (s.period[a] > 0) d[a] = d[a] - s.period[a] * simd::vround(d[a] * s.inv_period[a]);
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (r2 < s.law.h2) f(j, lane, d[0], d[1], d[2], r2);
    }
}

/// Step 1 for fluid particle i: its density and pressure.
[[gnu::always_inline]] CASCADE_HD inline void sph_density(std::size_t i, const SphView& s) {
  const ParticleArrays& p = s.p;
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
  Lanes8 fluid, walls;
  sph_row(s, xi, yi, zi, p.x, p.y, p.z, s.partner + s.row_begin[i], s.row_begin[i + 1] - s.row_begin[i],
          [&](std::uint32_t, std::uint32_t l, double, double, double, double r2) {
            fluid.s[l] = fluid.s[l] + sph::kernel_shape(r2, s.law);
          });
  sph_row(s, xi, yi, zi, s.bx, s.by, s.bz, s.fb_index + s.fb_begin[i], s.fb_begin[i + 1] - s.fb_begin[i],
          [&](std::uint32_t, std::uint32_t l, double, double, double, double r2) {
            walls.s[l] = walls.s[l] + sph::kernel_shape(r2, s.law);
          });
  double sum = 1.0 + fluid.total();
  sum += walls.total();
  const double rho = s.m_sigma * sum;
  s.rho[i] = rho;
  s.pressure[i] = sph_tait(rho, s.rest_density, s.eos_b);
  s.p_over_rho2[i] = s.pressure[i] / (rho * rho);
}

/// Step 2 for boundary particle q (walls at rest) under gravity g.
[[gnu::always_inline]] CASCADE_HD inline void sph_wall_pressure(std::size_t q, const SphView& s, const double g[3]) {
  Lanes8 w_sum, p_sum, head;
  sph_row(s, s.bx[q], s.by[q], s.bz[q], s.p.x, s.p.y, s.p.z, s.bf_index + s.bf_begin[q], s.bf_begin[q + 1] - s.bf_begin[q],
          [&](std::uint32_t j, std::uint32_t l, double dx, double dy, double dz, double r2) {
            const double w = sph::kernel_shape(r2, s.law);
            w_sum.s[l] = w_sum.s[l] + w;
            p_sum.s[l] = p_sum.s[l] + s.pressure[j] * w;
            head.s[l] = head.s[l] - s.rho[j] * (g[0] * dx + g[1] * dy + g[2] * dz) * w;  // g · (x_b − x_f) = −g · d
          });
  sph_wall_state(w_sum.total(), p_sum.total(), head.total(), s.rest_density, s.eos_b, false, s.b_pressure[q], s.b_rho[q],
                 s.b_p_over_rho2[q]);
}

/// Step 3 for fluid particle i: a_i = g + the pressure and viscosity terms of both rows.
[[gnu::always_inline]] CASCADE_HD inline void sph_acceleration(std::size_t i, const SphView& s, const double g[3]) {
  const ParticleArrays& p = s.p;
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i], vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
  const double pi = s.p_over_rho2[i], rhoi = s.rho[i];
  Lanes8 sx, sy, sz;
  const auto add = [&](std::uint32_t l, double f, double dx, double dy, double dz) {
    sx.s[l] = sx.s[l] + f * dx, sy.s[l] = sy.s[l] + f * dy, sz.s[l] = sz.s[l] + f * dz;
  };
  sph_row(s, xi, yi, zi, p.x, p.y, p.z, s.partner + s.row_begin[i], s.row_begin[i + 1] - s.row_begin[i],
          [&](std::uint32_t j, std::uint32_t l, double dx, double dy, double dz, double r2) {
            const double vr = (p.vx[j] - vxi) * dx + (p.vy[j] - vyi) * dy + (p.vz[j] - vzi) * dz;
            add(l, sph::pair_push(pi, s.p_over_rho2[j], rhoi, s.rho[j], vr, r2, s.law), dx, dy, dz);
          });
  sph_row(s, xi, yi, zi, s.bx, s.by, s.bz, s.fb_index + s.fb_begin[i], s.fb_begin[i + 1] - s.fb_begin[i],
          [&](std::uint32_t j, std::uint32_t l, double dx, double dy, double dz, double r2) {
            const double vr = -(vxi * dx + vyi * dy + vzi * dz);  // the wall at rest
            add(l, sph::pair_push(pi, s.b_p_over_rho2[j], rhoi, s.b_rho[j], vr, r2, s.law), dx, dy, dz);
          });
  p.ax[i] = g[0] + s.accel_scale * sx.total();
  p.ay[i] = g[1] + s.accel_scale * sy.total();
  p.az[i] = g[2] + s.accel_scale * sz.total();
}

// ---- the rebuild's wall rows: after the fluid's sort and rows (grid_bodies.hpp) ----------------

/// The boundary particles' grid as the grid bodies take it.
CASCADE_HD inline gpu::GridView sph_wall_grid(const SphView& s) {
  return {s.b_layout, s.b_first, s.b_last, s.bx, s.by, s.bz, s.nb};
}

/// Fluid slot i's wall row, SphSystem::list_boundary's: the boundary particles within h + skin,
/// in UniformGrid::for_each_near's order. count: the row's length; write: the row at `out`.
CASCADE_HD inline std::uint32_t sph_count_wall_row(std::size_t i, const SphView& s) {
  std::uint32_t c = 0;
  gpu::visit_in_box(sph_wall_grid(s), s.p.x[i], s.p.y[i], s.p.z[i], s.wall_reach,
                    [&](std::uint32_t, double, double, double, double) { ++c; });
  return c;
}
CASCADE_HD inline void sph_write_wall_row(std::size_t i, const SphView& s, std::uint32_t* out) {
  std::uint32_t k = 0;
  gpu::visit_in_box(sph_wall_grid(s), s.p.x[i], s.p.y[i], s.p.z[i], s.wall_reach,
                    [&](std::uint32_t j, double, double, double, double) { out[k++] = j; });
}

}  // namespace cascade::models
