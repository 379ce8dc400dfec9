#pragma once
/// \file A cascade of uniform grids for particles of very different sizes (seed 001, chapter
/// 6; MercuryDPM's hierarchical grid, Ogarko & Luding 2012). Each particle lives on the level
/// whose cell fits its interaction diameter; pairs are found on a particle's own level (half
/// stencil) and from each particle towards every coarser level, never towards a finer one, so
/// that every pair is found exactly once. See docs/grid.md.

#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

/// How to lay the levels.
struct MultilevelSpec {
  /// Fixed domain shared by all levels (required for periodic axes); absent: each level
  /// covers the bounding box of its particles.
  std::optional<Box> domain;
  std::array<bool, 3> periodic{false, false, false};
  /// Cell-size ratio between consecutive levels (> 1); the top level's cell is the largest
  /// interaction diameter.
  double ratio = 2.0;
  /// At most this many levels; smaller particles share the finest one.
  int max_levels = 12;
};

/// A pair found by the multilevel grid, in input indices.
struct LevelPair {
  std::uint32_t i, j;
  double r2;  ///< squared (minimum-image) distance
};

class MultilevelGrid {
 public:
  /// Sorts the particles into levels and builds one uniform grid per level. `reach[i]` is the
  /// interaction diameter of particle i: i and j are neighbours when
  /// |x_i - x_j| <= (reach_i + reach_j) / 2 (for spheres with a contact margin M:
  /// reach = 2 r + M). Throws cascade::Error for a negative or non-finite reach.
  void build(std::span<const double> x, std::span<const double> y, std::span<const double> z,
             std::span<const double> reach, const MultilevelSpec& spec);

  [[nodiscard]] int levels() const { return static_cast<int>(levels_.size()); }
  /// Cell size (largest reach) of level l; level 0 is the finest.
  [[nodiscard]] double cell_size(int l) const { return levels_[static_cast<std::size_t>(l)].cell; }
  /// Particles on level l.
  [[nodiscard]] std::size_t level_size(int l) const { return levels_[static_cast<std::size_t>(l)].ids.size(); }
  /// Candidates of the last for_each_pair_parallel: pairs the grids returned within a level's
  /// cell size, before the per-pair reach test (candidates per real pair measure the waste).
  [[nodiscard]] std::uint64_t candidates() const { return candidates_; }

  /// Bytes held by all levels.
  [[nodiscard]] std::size_t memory_bytes() const;

  /// Calls f(int worker, const LevelPair&) once for every neighbour pair, concurrently from
  /// thread_count() workers (f may only write per-worker state).
  template <class F>
  void for_each_pair_parallel(F&& f);

 private:
  struct Level {
    double cell = 0;
    std::vector<std::uint32_t> ids;   // input index of each member (in input order)
    std::vector<double> x, y, z;      // members' positions
    std::vector<double> reach;        // members' reach, in the grid's slot order
    UniformGrid grid;
  };
  std::vector<Level> levels_;
  std::vector<std::uint64_t> worker_candidates_;
  std::uint64_t candidates_ = 0;
};

template <class F>
void MultilevelGrid::for_each_pair_parallel(F&& f) {
  const int workers = thread_count();
  worker_candidates_.assign(static_cast<std::size_t>(workers) * 8, 0);  // one cache line each
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    Level& lv = levels_[l];
    if (lv.ids.empty()) continue;
    const std::span<const std::uint32_t> order = lv.grid.sorted_order();
    // Pairs within the level.
    lv.grid.for_each_pair_parallel(lv.cell, [&](int w, const PairGeometry& p) {
      ++worker_candidates_[static_cast<std::size_t>(w) * 8];
      const double reach = 0.5 * (lv.reach[p.i] + lv.reach[p.j]);
      if (p.r2 <= reach * reach) f(w, LevelPair{lv.ids[order[p.i]], lv.ids[order[p.j]], p.r2});
    });
    // Across levels, each pair once: from every member towards each coarser level (27 cells
    // there), or, when that is cheaper (a few large particles), from every member of the
    // coarser level into this one (the cells covering its reach here).
    for (std::size_t m = l + 1; m < levels_.size(); ++m) {
      Level& coarse = levels_[m];
      if (coarse.ids.empty()) continue;
      const std::span<const std::uint32_t> corder = coarse.grid.sorted_order();
      // Estimated work: cells visited plus candidates, for either direction.
      const double span = std::ceil(coarse.cell / lv.cell) * 2.0 + 1.0;
      double box_cells = 1.0;
      for (int a = 0; a < 3; ++a) box_cells *= std::min(span, double(lv.grid.dims()[a]));
      const double upward = double(lv.ids.size()) * (27.0 + 27.0 * double(coarse.ids.size()) / double(coarse.grid.cell_count()));
      const double downward = double(coarse.ids.size()) * box_cells * (1.0 + double(lv.ids.size()) / double(lv.grid.cell_count()));
      if (upward <= downward) {
        parallel_for(lv.ids.size(), [&](std::size_t b, std::size_t e, int w) {
          for (std::size_t s = b; s < e; ++s) {
            const std::uint32_t a = lv.ids[order[s]];
            const double ra = lv.reach[s];
            coarse.grid.for_each_near(lv.grid.sorted_x()[s], lv.grid.sorted_y()[s], lv.grid.sorted_z()[s],
                                      coarse.cell, [&](const PairGeometry& p) {
                                        ++worker_candidates_[static_cast<std::size_t>(w) * 8];
                                        const double reach = 0.5 * (ra + coarse.reach[p.j]);
                                        if (p.r2 <= reach * reach) f(w, LevelPair{a, coarse.ids[corder[p.j]], p.r2});
                                      });
          }
        }, 64);
      } else {
        parallel_for(coarse.ids.size(), [&](std::size_t b, std::size_t e, int w) {
          for (std::size_t s = b; s < e; ++s) {
            const std::uint32_t c = coarse.ids[corder[s]];
            const double rc = coarse.reach[s];
            // A partner here has reach <= lv.cell: the pair is within (rc + lv.cell) / 2.
            lv.grid.for_each_in_box(coarse.grid.sorted_x()[s], coarse.grid.sorted_y()[s], coarse.grid.sorted_z()[s],
                                    0.5 * (rc + lv.cell), [&](const PairGeometry& p) {
                                      ++worker_candidates_[static_cast<std::size_t>(w) * 8];
                                      const double reach = 0.5 * (rc + lv.reach[p.j]);
                                      if (p.r2 <= reach * reach) f(w, LevelPair{lv.ids[order[p.j]], c, p.r2});
                                    });
          }
        }, 1);
      }
    }
  }
  candidates_ = 0;
  for (std::size_t w = 0; w < worker_candidates_.size(); w += 8) candidates_ += worker_candidates_[w];
}

}  // namespace cascade
