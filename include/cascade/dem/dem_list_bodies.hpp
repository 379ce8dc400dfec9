#pragma once
/// \file The sphere DEM's neighbour-list rebuild (DemEngine::rebuild, one process, the uniform
/// grid) as per-element bodies (CASCADE_HD), for a step backend that rebuilds on its own copy of
/// the particles (src/gpu/cuda/device_dem.cu; its host emulation in the gpu-host tests):
///   1. history_count/write(i)  the springs that are set, by the old list: keep_history's rows
///                              (reverse entries by owner id, then the row by partner id, then
///                              the walls as kWallKey | wall)
///   2. the sort into grid order (grid_bodies.hpp's keys, a stable sort, every array gathered)
///   3. pair_count/write(i)     the half list: partners j within r_i + r_j + skin with
///                              id_i < id_j among the 27 cells, then sort_row by partner id
///   4. entry_rows, the transpose (core/csr_bodies.hpp), sort_row by owner id: the reverse rows
///   5. carry_springs(i)        each entry's old spring found by key in the old row of its owner,
///                              the partner's kSpringSet bit where it is set
///   6. wall_count/write(i), carry_wall_springs(i), list_position(i)
/// The arithmetic is DemEngine::rebuild's, so the list, its order and its springs are the CPU's.
/// C++17: nvcc compiles it.

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "cascade/core/hd.hpp"
#include "cascade/dem/dem_bodies.hpp"
#include "cascade/grid/grid_bodies.hpp"

namespace cascade::dem {

/// A history key for a wall (DemEngine::kWallTag), and an entry's spring-set bit (kSpringSet).
inline constexpr std::uint32_t kWallKey = 0x80000000u;
inline constexpr std::uint32_t kSpringSetBit = 0x80000000u;

/// Whether a spring is set: any bit of its three numbers (a JKR neck held at zero is (−0, 0, 0)).
CASCADE_HD inline bool spring_set(const double* xi) {
  std::uint64_t b[3];
  std::memcpy(b, xi, sizeof b);
  return (b[0] | b[1] | b[2]) != 0;
}

/// Step 1, the old list's springs that are set (view: the list before the rebuild, id its
/// slots' ids), for slot i: f(key, spring) in keep_history's order.
template <class F>
CASCADE_HD inline void visit_history(std::size_t i, const StepView& v, const std::uint32_t* id, F&& f) {
  for (std::uint32_t q = v.rev_begin[i]; q < v.rev_begin[i + 1]; ++q) {
    const std::uint32_t k = v.rev[q];
    if (spring_set(v.spring + 3 * std::size_t{k})) f(id[v.owner[k]], v.spring + 3 * std::size_t{k});
  }
  for (std::uint32_t k = v.row_begin[i]; k < v.row_begin[i + 1]; ++k)
    if (spring_set(v.spring + 3 * std::size_t{k})) f(id[v.partner[k] & kPartnerBits], v.spring + 3 * std::size_t{k});
  for (std::uint32_t k = v.wall_begin[i]; k < v.wall_begin[i + 1]; ++k)
    if (spring_set(v.wall_spring + 3 * std::size_t{k})) f(kWallKey | v.wall[k], v.wall_spring + 3 * std::size_t{k});
}
CASCADE_HD inline std::uint32_t history_count(std::size_t i, const StepView& v, const std::uint32_t* id) {
  std::uint32_t c = 0;
  visit_history(i, v, id, [&](std::uint32_t, const double*) { ++c; });
  return c;
}
CASCADE_HD inline void history_write(std::size_t i, const StepView& v, const std::uint32_t* id, const std::uint32_t* begin,
                                     std::uint32_t* key, double* xi) {
  std::uint32_t at = begin[i];
  visit_history(i, v, id, [&](std::uint32_t k, const double* s) {
    key[at] = k;
    for (int c = 0; c < 3; ++c) xi[3 * std::size_t{at} + c] = s[c];
    ++at;
  });
}

/// What the list's bodies read after the sort: the particles in their new slots (positions in
/// the grid view), their ids and radii, the reach beyond contact, the walls and which are active.
struct ListBuild {
  gpu::GridView grid;  ///< the new order's positions and cells
  double cutoff2;      ///< the cell edge squared: no pair reaches further
  const std::uint32_t* id;
  const double* radius;
  double skin;         ///< skin + range: a pair within r_i + r_j + skin is listed, a wall within r + skin
  const PlaneWall* walls;
  const std::uint8_t* wall_active;
  std::uint32_t wall_count;
};

/// Step 3 for slot i: f(j) for its partners of higher id (in the grid's order; sort_row then
/// orders them by id).
template <class F>
CASCADE_HD inline void visit_pairs(std::size_t i, const ListBuild& b, F&& f) {
  const std::uint32_t me = static_cast<std::uint32_t>(i);
  gpu::visit_partners<true>(b.grid, me, b.cutoff2, [&](std::uint32_t j, double, double, double, double r2) {
    const double reach = b.radius[i] + b.radius[j] + b.skin;
    if (r2 <= reach * reach && b.id[i] < b.id[j]) f(j);
  });
}
CASCADE_HD inline std::uint32_t pair_count(std::size_t i, const ListBuild& b) {
  std::uint32_t c = 0;
  visit_pairs(i, b, [&](std::uint32_t) { ++c; });
  return c;
}
CASCADE_HD inline void pair_write(std::size_t i, const ListBuild& b, const std::uint32_t* begin, std::uint32_t* partner) {
  std::uint32_t at = begin[i];
  visit_pairs(i, b, [&](std::uint32_t j) { partner[at++] = j; });
}

/// Step 5 for slot i (old: the slot it had before the sort): every entry's spring from the old
/// row, by its partner's id, and the spring-set bit where one was found set.
CASCADE_HD inline void carry_springs(std::size_t i, std::uint32_t old, const std::uint32_t* id, const std::uint32_t* row_begin,
                                     std::uint32_t* partner, double* spring, const std::uint32_t* hist_begin,
                                     const std::uint32_t* hist_key, const double* hist_xi) {
  for (std::uint32_t k = row_begin[i]; k < row_begin[i + 1]; ++k) {
    double* xi = spring + 3 * std::size_t{k};
    xi[0] = xi[1] = xi[2] = 0.0;
    const std::uint32_t key = id[partner[k]];
    for (std::uint32_t q = hist_begin[old]; q < hist_begin[old + 1]; ++q)
      if (hist_key[q] == key) {
        for (int c = 0; c < 3; ++c) xi[c] = hist_xi[3 * std::size_t{q} + c];
        break;
      }
    if (spring_set(xi)) partner[k] |= kSpringSetBit;
  }
}

/// Step 6 for slot i: the active walls within r + skin (signed distance along the normal).
template <class F>
CASCADE_HD inline void visit_walls(std::size_t i, const ListBuild& b, F&& f) {
  const double* x = b.grid.x;
  const double* y = b.grid.y;
  const double* z = b.grid.z;
  for (std::uint32_t w = 0; w < b.wall_count; ++w) {
    if (!b.wall_active[w]) continue;
    const PlaneWall& wall = b.walls[w];
    const double dist = (x[i] - wall.point[0]) * wall.normal[0] + (y[i] - wall.point[1]) * wall.normal[1] +
                        (z[i] - wall.point[2]) * wall.normal[2];
    if (dist < b.radius[i] + b.skin) f(w);
  }
}
CASCADE_HD inline std::uint32_t wall_count(std::size_t i, const ListBuild& b) {
  std::uint32_t c = 0;
  visit_walls(i, b, [&](std::uint32_t) { ++c; });
  return c;
}
/// The walls of slot i into wall[begin[i] ...], their springs carried from the old row.
CASCADE_HD inline void wall_write(std::size_t i, std::uint32_t old, const ListBuild& b, const std::uint32_t* begin,
                                  std::uint32_t* wall, double* wall_spring, const std::uint32_t* hist_begin,
                                  const std::uint32_t* hist_key, const double* hist_xi) {
  std::uint32_t at = begin[i];
  visit_walls(i, b, [&](std::uint32_t w) {
    double* xi = wall_spring + 3 * std::size_t{at};
    xi[0] = xi[1] = xi[2] = 0.0;
    for (std::uint32_t q = hist_begin[old]; q < hist_begin[old + 1]; ++q)
      if (hist_key[q] == (kWallKey | w)) {
        for (int c = 0; c < 3; ++c) xi[c] = hist_xi[3 * std::size_t{q} + c];
        break;
      }
    wall[at++] = w;
  });
}

}  // namespace cascade::dem
