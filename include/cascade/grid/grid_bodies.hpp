#pragma once
/// \file The uniform grid of seed 000's Algorithm 5 as per-element bodies, one call per particle
/// or per slot, for the GPU launches (src/gpu/cuda/device_grid.cu) and for their host emulation in the
/// tests (core/host_launch.hpp):
///   1. key:     key[i] = cell_key(layout, x[i], y[i], z[i])          (UniformGrid::cell_of's own code)
///   2. sort:    the (key, index) pairs by key, stably (CUB's radix sort on the device)
///   3. bounds:  mark_cell_bounds(slot, ...) writes first/last of every occupied cell
///   4. pairs:   count_partners(slot, ...), an exclusive scan, write_partners(slot, ...): every
///               slot's partners in the 27 cells, j > slot, r² <= cutoff² — a compressed list
///               (<true>: every other slot, the full rows of NeighborList::build_full, in its order)
/// The arithmetic is the CPU grid's (pair_kernel.inl: the same fma for r² and the minimum
/// image), so the pairs are exactly UniformGrid's, slot for slot. Nothing here allocates, throws
/// or touches the standard library beyond <cmath>'s device-safe functions.

#include <cmath>
#include <cstdint>

#include "cascade/core/hd.hpp"

namespace cascade::gpu {

/// A cell no particle is in: first == last == kEmptyCell (the seed's default value D).
inline constexpr std::uint32_t kEmptyCell = 0xffffffffu;

/// The grid's layout as plain numbers a kernel can take by value (UniformGrid::layout()).
struct GridLayout {
  std::uint32_t dims[3];
  double inv_dims[3];
  double origin[3];
  double inv_edge[3];
  bool periodic[3];
  double period[3];      ///< extent on periodic axes, 0 elsewhere
  double inv_period[3];  ///< 1 / period, 0 elsewhere
};

/// The cell coordinate of p along one axis: outside points clamp to the border cells, periodic
/// axes wrap, NaN gives 0 (no undefined conversion). UniformGrid::axis_cell is this function.
CASCADE_HD inline std::uint32_t axis_cell(double p, double origin, double inv_edge, std::uint32_t dims, double inv_dims,
                                          bool periodic) {
  double t = (p - origin) * inv_edge;
  t -= (periodic ? 1.0 : 0.0) * static_cast<double>(dims) * std::floor(t * inv_dims);
  const double top = static_cast<double>(dims - 1);
  t = t > 0.0 ? t : 0.0;
  t = t < top ? t : top;
  return static_cast<std::uint32_t>(t);
}

CASCADE_HD inline std::uint32_t axis_cell(const GridLayout& g, double p, int a) {
  return axis_cell(p, g.origin[a], g.inv_edge[a], g.dims[a], g.inv_dims[a], g.periodic[a]);
}

/// Step 1: the linear cell index (x fastest) of a point.
CASCADE_HD inline std::uint32_t cell_key(const GridLayout& g, double x, double y, double z) {
  return axis_cell(g, x, 0) + g.dims[0] * (axis_cell(g, y, 1) + g.dims[1] * axis_cell(g, z, 2));
}

/// Step 3, for one slot of the sorted keys: the slot that starts a cell writes first[cell], the
/// slot that ends one writes last[cell] (inclusive, as the seed's). first and last start filled
/// with kEmptyCell; every slot writes different cells, so the calls need no order and no atomics.
CASCADE_HD inline void mark_cell_bounds(std::uint32_t slot, const std::uint32_t* sorted_key, std::uint32_t n,
                                        std::uint32_t* first, std::uint32_t* last) {
  const std::uint32_t key = sorted_key[slot];
  if (slot == 0 || sorted_key[slot - 1] != key) first[key] = slot;
  if (slot + 1 == n || sorted_key[slot + 1] != key) last[key] = slot;
}

/// What the pair bodies read: the layout, the cells' bounds and the positions in slot order.
struct GridView {
  GridLayout layout;
  const std::uint32_t* first;
  const std::uint32_t* last;
  const double* x;
  const double* y;
  const double* z;
  std::uint32_t n;
};

/// x_j − p at the minimum image and its square, the CPU pair kernel's arithmetic (pair_kernel.inl:
/// the fma for the wrap and for r²).
CASCADE_HD inline double grid_separation(const GridView& v, std::uint32_t j, double px, double py, double pz, double& dx,
                                         double& dy, double& dz) {
  const GridLayout& g = v.layout;
  dx = v.x[j] - px, dy = v.y[j] - py, dz = v.z[j] - pz;
  if (g.periodic[0]) dx = std::fma(-g.period[0], std::nearbyint(dx * g.inv_period[0]), dx);
  if (g.periodic[1]) dy = std::fma(-g.period[1], std::nearbyint(dy * g.inv_period[1]), dy);
  if (g.periodic[2]) dz = std::fma(-g.period[2], std::nearbyint(dz * g.inv_period[2]), dz);
  return std::fma(dz, dz, std::fma(dy, dy, dx * dx));
}

/// Calls emit(j, dx, dy, dz, r2) for every partner within the cutoff among the 27 cells around
/// the slot's cell (each neighbouring cell once, also where a periodic axis has fewer than three
/// cells): with kFull every other slot, in the CPU's full-stencil order (NeighborList::
/// build_full's rows: cells in ascending z, y, x, slots ascending in each), else those j > slot
/// (the half list). dx = x_j − x_slot at the minimum image.
template <bool kFull = false, class Emit>
CASCADE_HD inline void visit_partners(const GridView& v, std::uint32_t slot, double cutoff2, Emit&& emit) {
  const GridLayout& g = v.layout;
  const double px = v.x[slot], py = v.y[slot], pz = v.z[slot];
  const std::uint32_t at[3] = {axis_cell(g, px, 0), axis_cell(g, py, 1), axis_cell(g, pz, 2)};
  // The distinct cells along each axis, ascending (as the CPU's stencil takes them): at − 1, at,
  // at + 1, wrapped on periodic axes, cut at the borders elsewhere; a wrap that meets itself (one
  // or two cells) is taken once.
  std::uint32_t cells[3][3];
  int count[3];
  for (int a = 0; a < 3; ++a) {
    count[a] = 0;
    for (int o = -1; o <= 1; ++o) {
      long c = static_cast<long>(at[a]) + o;
      const long d = static_cast<long>(g.dims[a]);
      if (g.periodic[a]) c = (c + d) % d;
      else if (c < 0 || c >= d) continue;
      bool seen = false;
      for (int k = 0; k < count[a]; ++k) seen = seen || cells[a][k] == static_cast<std::uint32_t>(c);
      if (seen) continue;
      int k = count[a]++;  // insertion keeps the (at most three) cells ascending
      for (; k > 0 && cells[a][k - 1] > static_cast<std::uint32_t>(c); --k) cells[a][k] = cells[a][k - 1];
      cells[a][k] = static_cast<std::uint32_t>(c);
    }
  }
  for (int cz = 0; cz < count[2]; ++cz)
    for (int cy = 0; cy < count[1]; ++cy)
      for (int cx = 0; cx < count[0]; ++cx) {
        const std::uint32_t cell = cells[0][cx] + g.dims[0] * (cells[1][cy] + g.dims[1] * cells[2][cz]);
        const std::uint32_t f = v.first[cell];
        if (f == kEmptyCell) continue;
        const std::uint32_t l = v.last[cell];
        for (std::uint32_t j = kFull ? f : (f > slot ? f : slot + 1); j <= l; ++j) {
          if (kFull && j == slot) continue;
          double dx, dy, dz;
          const double r2 = grid_separation(v, j, px, py, pz, dx, dy, dz);
          if (r2 <= cutoff2) emit(j, dx, dy, dz, r2);
        }
      }
}

/// Calls emit(j, dx, dy, dz, r2) for every slot within `cutoff` of the point (px, py, pz), in
/// UniformGrid::for_each_in_box's order: the cells of the box [p − cutoff, p + cutoff] (clamped
/// to the grid, each cell once on periodic axes), z then y, each row's x cells as one run or, where
/// a periodic x wraps, two; slots ascending; dx = x_j − p at the minimum image, r² <= cutoff² (the
/// CPU kernel's arithmetic). A model's rows into a fixed grid of other particles (SPH's walls).
template <class Emit>
CASCADE_HD inline void visit_in_box(const GridView& v, double px, double py, double pz, double cutoff, Emit&& emit) {
  const GridLayout& g = v.layout;
  if (v.n == 0) return;
  const double p[3] = {px, py, pz};
  long long first[3], count[3];
  for (int a = 0; a < 3; ++a) {
    const long long n = g.dims[a];
    double lo = (p[a] - cutoff - g.origin[a]) * g.inv_edge[a], hi = (p[a] + cutoff - g.origin[a]) * g.inv_edge[a];
    if (g.periodic[a]) {
      const long long c0 = static_cast<long long>(std::floor(lo)), c1 = static_cast<long long>(std::floor(hi));
      count[a] = c1 - c0 + 1 < n ? c1 - c0 + 1 : n;
      first[a] = ((c0 % n) + n) % n;
    } else {
      const double top = static_cast<double>(n - 1);  // std::clamp's order: NaN stays NaN
      lo = lo < 0.0 ? 0.0 : (top < lo ? top : lo);
      hi = hi < 0.0 ? 0.0 : (top < hi ? top : hi);
      if (!(lo <= hi)) return;
      first[a] = static_cast<long long>(lo);
      count[a] = static_cast<long long>(hi) - first[a] + 1;
    }
  }
  const double cutoff2 = cutoff * cutoff;
  const long long nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  const auto run = [&](long long row, long long x0, long long x1) {
    for (long long cx = x0; cx <= x1; ++cx) {
      const std::uint32_t cell = static_cast<std::uint32_t>(cx + nx * row);
      const std::uint32_t f = v.first[cell];
      if (f == kEmptyCell) continue;
      for (std::uint32_t j = f; j <= v.last[cell]; ++j) {
        double dx, dy, dz;
        const double r2 = grid_separation(v, j, px, py, pz, dx, dy, dz);
        if (r2 <= cutoff2) emit(j, dx, dy, dz, r2);
      }
    }
  };
  for (long long dz = 0; dz < count[2]; ++dz) {
    const long long cz = (first[2] + dz) % nz;
    for (long long dy = 0; dy < count[1]; ++dy) {
      const long long row = (first[1] + dy) % ny + ny * cz;
      const long long x0 = first[0], x1 = first[0] + count[0] - 1;
      if (x1 < nx) {
        run(row, x0, x1);
      } else {
        run(row, x0, nx - 1);
        run(row, 0, x1 - nx);
      }
    }
  }
}

/// Step 4a: how many partners the slot has (the scan of these counts gives each slot's offset).
template <bool kFull = false>
CASCADE_HD inline std::uint32_t count_partners(const GridView& v, std::uint32_t slot, double cutoff2) {
  std::uint32_t k = 0;
  visit_partners<kFull>(v, slot, cutoff2, [&](std::uint32_t, double, double, double, double) { ++k; });
  return k;
}

/// Step 4b: the slot's partners into partner[offset ...], in visit order.
template <bool kFull = false>
CASCADE_HD inline void write_partners(const GridView& v, std::uint32_t slot, double cutoff2, std::uint32_t offset,
                                      std::uint32_t* partner) {
  visit_partners<kFull>(v, slot, cutoff2, [&](std::uint32_t j, double, double, double, double) { partner[offset++] = j; });
}

}  // namespace cascade::gpu
