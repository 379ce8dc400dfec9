#pragma once
// Internal to the SPH model (sph.cpp, sph_solids.cpp): the vectorised pieces that walls and
// moving solids share.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/math.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/simd.hpp"
#include "cascade/grid/verlet_list.hpp"

namespace cascade::models::sph_detail {

using simd::Vec;
inline constexpr std::size_t kLanes = Vec::kLanes;

// x_j - x_i over a run of list entries: gathered, wrapped on periodic axes.
struct Separation {
  const double* period;
  bool periodic;
  Vec operator()(const double* xs, const std::uint32_t* j, simd::Mask m, Vec xi, int axis) const {
    Vec d = simd::gather(xs, j, m) - xi;
    if (periodic && period[axis] > 0) d = d - Vec(period[axis]) * simd::vround(d * Vec(1.0 / period[axis]));
    return d;
  }
};

// Rows of partners in compressed form (begin: rows + 1 offsets; index padded for the SIMD
// gathers): each(i, add) calls add(j) for each partner j of row i, in the order it is to be
// kept; it runs twice per row (counts, then entries), rows in parallel.
template <class Each>
void build_rows(std::size_t rows, AlignedVector<std::uint32_t>& begin, AlignedVector<std::uint32_t>& index,
                std::size_t grain, Each&& each) {
  resize_with_slack(begin, rows + 1);
  begin[0] = 0;
  parallel_for(rows, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      std::uint32_t c = 0;
      each(i, [&](std::uint32_t) { ++c; });
      begin[i + 1] = c;
    }
  }, grain);
  for (std::size_t i = 0; i < rows; ++i) begin[i + 1] += begin[i];
  resize_with_slack(index, begin[rows] + VerletList::kPadding);
  parallel_for(rows, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      std::uint32_t at = begin[i];
      each(i, [&](std::uint32_t j) { index[at++] = j; });
    }
  }, grain);
}

// The transpose of `rows` rows (begin, index) over `columns`: row j of the result lists the i
// whose rows name j, in increasing i.
inline void transpose_rows(std::size_t rows, std::size_t columns, const std::uint32_t* begin, const std::uint32_t* index,
                           AlignedVector<std::uint32_t>& out_begin, AlignedVector<std::uint32_t>& out_index,
                           AlignedVector<std::uint32_t>& cursor) {
  resize_with_slack(out_begin, columns + 1);
  std::fill(out_begin.begin(), out_begin.begin() + static_cast<std::ptrdiff_t>(columns + 1), 0u);
  for (std::uint32_t k = 0; k < begin[rows]; ++k) ++out_begin[index[k] + 1];
  for (std::size_t j = 0; j < columns; ++j) out_begin[j + 1] += out_begin[j];
  resize_with_slack(out_index, out_begin[columns] + VerletList::kPadding);
  resize_with_slack(cursor, columns);
  std::copy(out_begin.begin(), out_begin.begin() + static_cast<std::ptrdiff_t>(columns), cursor.begin());
  for (std::uint32_t i = 0; i < rows; ++i)
    for (std::uint32_t k = begin[i]; k < begin[i + 1]; ++k) out_index[cursor[index[k]]++] = i;
}

// Boundary particles (fixed walls or moving solids) and their fluid partners (CSR by boundary
// particle), and where their pressures go.
struct BoundaryPressures {
  const double *bx, *by, *bz;
  const double *ax = nullptr, *ay = nullptr, *az = nullptr;  // per particle; nullptr: at rest
  const std::uint32_t *begin, *index;
  double *pressure, *rho, *p_over_rho2;
  std::size_t count;
};

// Adami, Hu & Adams 2012, eq. 27: the fluid's pressure Shepard-interpolated to each boundary
// particle plus the head between them, ρ_f (g − a_b)·(x_b − x_f); its density from the inverse
// equation of state. A wall then pushes as the fluid beside it would, also where that fluid's
// own pressure is 0 (a free surface meeting a wall).
struct FluidAt {
  const double *x, *y, *z, *rho, *p;
  double h, rest_density, eos_b;
  bool incompressible;
  Separation sep;
};

inline void extrapolate_pressures(const FluidAt& f, const BoundaryPressures& b, const Vec3& gv) {
  const double h2 = f.h * f.h, inv_h = 1.0 / f.h, rho0 = f.rest_density, B = f.eos_b;
  parallel_for(b.count, [&](std::size_t first, std::size_t end, int) {
    for (std::size_t q = first; q < end; ++q) {
      const Vec xb(b.bx[q]), yb(b.by[q]), zb(b.bz[q]);
      const double g[3] = {b.ax ? gv[0] - b.ax[q] : gv[0], b.ay ? gv[1] - b.ay[q] : gv[1], b.az ? gv[2] - b.az[q] : gv[2]};
      Vec sw(0.0), sp(0.0), sg(0.0);
      const std::uint32_t* j = b.index + b.begin[q];
      const std::uint32_t count = b.begin[q + 1] - b.begin[q];
      for (std::uint32_t k = 0; k < count; k += kLanes) {
        auto mask = simd::first_lanes<Vec>(count - k);
        const Vec dx = f.sep(f.x, j + k, mask, xb, 0), dy = f.sep(f.y, j + k, mask, yb, 1), dz = f.sep(f.z, j + k, mask, zb, 2);
        const Vec r2 = dx * dx + dy * dy + dz * dz;
        mask = mask & (r2 < Vec(h2));
        const Vec u = simd::vsqrt(r2) * Vec(inv_h), t = Vec(1.0) - u, t2 = t * t;
        const Vec w = simd::select(mask, t2 * t2 * (Vec(1.0) + Vec(4.0) * u), Vec(0.0));
        sw = sw + w;
        sp = sp + simd::gather(f.p, j + k, mask) * w;
        // g · (x_b - x_f) = -g · d
        sg = sg - simd::gather(f.rho, j + k, mask) * (Vec(g[0]) * dx + Vec(g[1]) * dy + Vec(g[2]) * dz) * w;
      }
      const double wsum = simd::reduce_add(sw);
      const double pb = wsum > 0 ? std::max(0.0, (simd::reduce_add(sp) + simd::reduce_add(sg)) / wsum) : 0.0;
      b.pressure[q] = pb;
      b.rho[q] = f.incompressible ? rho0 : rho0 * std::pow(pb / B + 1.0, 1.0 / 7.0);
      b.p_over_rho2[q] = pb / (b.rho[q] * b.rho[q]);
    }
  }, 256);
}

}  // namespace cascade::models::sph_detail
