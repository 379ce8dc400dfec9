#pragma once
/// \file The uniform spatial grid of seed 000 (Algorithm 5): a cell key per particle, a counting
/// sort by key, the first/last slot of every cell, and pair enumeration over the 27 neighbouring
/// cells. See docs/grid.md for the design, the memory per particle and the measured costs.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>
#include <utility>


#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/grid/grid_bodies.hpp"
#include "cascade/grid/pair_kernel.hpp"

namespace cascade {

/// An axis-aligned box [min, max].
struct Box {
  std::array<double, 3> min{};
  std::array<double, 3> max{};
};

/// Bounding box of the finite coordinates (one pass, vectorised: non-finite values are masked
/// out by selects); a set with none gives the unit box at the origin.
[[nodiscard]] Box bounding_box(std::span<const double> x, std::span<const double> y, std::span<const double> z);

/// How to lay the grid over the particles.
struct GridSpec {
  /// Smallest allowed cell edge: the largest interaction distance (see cell_size.hpp).
  double cell_size = 0.0;
  /// Fixed domain; particles outside it are clamped into the border cells (still correct).
  /// Absent: the particles' bounding box, recomputed at every build.
  std::optional<Box> domain;
  /// Periodic axes (minimum image); a periodic axis needs `domain` and an extent of at least
  /// twice the cutoff used when enumerating pairs.
  std::array<bool, 3> periodic{false, false, false};
  /// Upper bound on the number of cells; cells are enlarged (never shrunk) to respect it.
  /// 0 chooses max(8 n, 4096): more cells than that only cost memory and zeroing time.
  std::size_t max_cells = 0;
  /// The input lists the particles in the previous build's sorted order (a simulation that
  /// keeps its arrays in grid order). Then the particles that stayed in their cell are still
  /// sorted, and when fewer than `adaptive_fraction` of them moved, the build repairs the
  /// order — the movers sorted and merged in (Oliveira et al. 2013) — instead of a full
  /// counting sort. The result is the same either way. Ignored when the particle count or the
  /// cell layout changed.
  bool previous_order = false;
  /// Largest fraction of movers for the repair; negative: the measured crossover
  /// (kAdaptiveCrossover, docs/grid.md); 0: never repair.
  double adaptive_fraction = -1.0;
};

/// Fraction of particles changing cells below which repairing the previous order beats the
/// full counting sort, measured by `cascade bench grid --movers F` (docs/grid.md): at 10^5 and
/// 10^6 points on 2 threads the repair is faster below 1 % (1.2-3.8x), even at 1 % and slower
/// from 3 %.
inline constexpr double kAdaptiveCrossover = 0.01;

/// One pair found by the grid. Indices are slots in the grid's sorted order: map them back with
/// UniformGrid::original_index, or keep particle data in sorted order (UniformGrid::gather).
struct PairGeometry {
  std::uint32_t i;  ///< slot of the first particle
  std::uint32_t j;  ///< slot of the second particle
  double dx;        ///< x_j - x_i (minimum image on periodic axes)
  double dy;        ///< y_j - y_i
  double dz;        ///< z_j - z_i
  double r2;        ///< dx² + dy² + dz²
};

/// Neighbours of one particle as a structure of arrays (the grid's hit buffer): slot i, and for
/// k < count the partner slot j[k] with separation dx[k], dy[k], dz[k] (x_j - x_i) and r2[k].
/// The arrays are 64-byte aligned.
struct NeighborBatch {
  std::uint32_t i;
  std::uint32_t count;
  const std::uint32_t* j;
  const double* dx;
  const double* dy;
  const double* dz;
  const double* r2;
};

/// Uniform grid with counting-sorted cells. Buffers grow to the largest size seen and are then
/// reused: rebuilding and enumerating allocate nothing once capacity is reached.
class UniformGrid {
 public:
  /// Sorts the particles into cells: keys, parallel counting sort (stable: within a cell,
  /// particles keep their input order), first/last offsets, and a sorted copy of the
  /// positions. Throws cascade::Error for an invalid spec or more than 2^32 - 1 particles.
  void build(std::span<const double> x, std::span<const double> y, std::span<const double> z,
             const GridSpec& spec);

  /// Number of particles in the last build.
  [[nodiscard]] std::size_t size() const { return n_; }
  /// Whether the last build repaired the previous order (GridSpec::previous_order), and how
  /// many particles had changed cells (counted only when previous_order was set).
  [[nodiscard]] bool last_build_repaired() const { return repaired_; }
  [[nodiscard]] std::size_t last_movers() const { return movers_count_; }
  /// Cells per axis.
  [[nodiscard]] std::array<std::uint32_t, 3> dims() const { return dims_; }
  /// Total number of cells.
  [[nodiscard]] std::size_t cell_count() const { return cell_count_; }
  /// Actual cell edge per axis (at least GridSpec::cell_size).
  [[nodiscard]] std::array<double, 3> cell_edge() const { return edge_; }
  /// Lower corner of cell (0, 0, 0).
  [[nodiscard]] std::array<double, 3> origin() const { return origin_; }
  /// The layout build() gives `n` particles in `box` (spec.domain, or their bounding_box): for a
  /// step backend that sorts its particles into grid order itself (no checks: build's are not made).
  [[nodiscard]] static gpu::GridLayout layout_for(const Box& box, const GridSpec& spec, std::size_t n);
  /// The layout as the GPU's bodies take it (grid/grid_bodies.hpp): the same cells, the same keys.
  [[nodiscard]] gpu::GridLayout layout() const {
    gpu::GridLayout g{};
    for (int a = 0; a < 3; ++a) {
      g.dims[a] = dims_[a], g.inv_dims[a] = inv_dims_[a], g.origin[a] = origin_[a], g.inv_edge[a] = inv_edge_[a];
      g.periodic[a] = periodic_[a], g.period[a] = period_[a], g.inv_period[a] = inv_period_[a];
    }
    return g;
  }
  /// Linear index (x fastest) of the cell that holds the point; clamped or wrapped like build.
  [[nodiscard]] std::uint32_t cell_of(double x, double y, double z) const {
    return axis_cell(x, 0) + dims_[0] * (axis_cell(y, 1) + dims_[1] * axis_cell(z, 2));
  }
  /// The particles of cell c occupy slots [cell_begin(c), cell_end(c)) — the seed's first and
  /// last arrays (last = end - 1; an empty cell has begin == end).
  [[nodiscard]] std::uint32_t cell_begin(std::size_t c) const { return start_[c]; }
  [[nodiscard]] std::uint32_t cell_end(std::size_t c) const { return start_[c + 1]; }
  /// Input index of the particle in `slot`.
  [[nodiscard]] std::uint32_t original_index(std::uint32_t slot) const { return order_[slot]; }
  /// Slot → input index for all particles.
  [[nodiscard]] std::span<const std::uint32_t> sorted_order() const { return {order_.data(), n_}; }
  /// Sorted positions: sorted_x()[slot] is the x of particle original_index(slot).
  [[nodiscard]] const double* sorted_x() const { return pos_[0].data(); }
  [[nodiscard]] const double* sorted_y() const { return pos_[1].data(); }
  [[nodiscard]] const double* sorted_z() const { return pos_[2].data(); }

  /// Reorders per-particle data into sorted order: dst[slot] = src[original_index(slot)].
  template <class T>
  void gather(std::span<const T> src, std::span<T> dst) const;

  /// Calls f(const PairGeometry&) once for every pair with distance <= cutoff (half stencil:
  /// each unordered pair once, with slot i < slot j). Single thread, deterministic order.
  template <class F>
  void for_each_pair(double cutoff, F&& f) const;

  /// Half stencil on thread_count() workers: f(int worker, const PairGeometry&) is called
  /// concurrently from several threads, so f must only write per-worker state. Worker w visits
  /// a contiguous run of cells; concatenating per-worker results in worker order gives the
  /// order of for_each_pair, whatever the thread count.
  template <class F>
  void for_each_pair_parallel(double cutoff, F&& f) const;

  /// Full stencil, for gather-style kernels: f(int worker, const PairGeometry&) for every
  /// ordered pair (i, j), i != j, with distance <= cutoff, so each pair is seen from both
  /// sides. All calls for one i come from the same worker, so f may write the data of i.
  template <class F>
  void for_each_neighbor(double cutoff, F&& f) const;

  /// for_each_neighbor in batches, for kernels that vectorise over the neighbours or keep the
  /// sums of i in registers: f(int worker, const NeighborBatch&) receives all the neighbours of
  /// particle i, in for_each_neighbor's order, in one or more consecutive batches (at most
  /// detail::HitBuffer::kCapacity each). The batching depends only on the particles, never on
  /// the thread count.
  template <class F>
  void for_each_neighbor_batch(double cutoff, F&& f) const;

  /// Calls f(const PairGeometry&) for every particle within `cutoff` of the point (px, py, pz),
  /// which need not be one of the grid's particles (used across the levels of the multilevel
  /// grid); in the geometry, i is kQueryPoint and d = x_j - point. cutoff <= cell edge.
  template <class F>
  void for_each_near(double px, double py, double pz, double cutoff, F&& f) const;
  static constexpr std::uint32_t kQueryPoint = ~std::uint32_t{0};

  /// Like for_each_near, for any cutoff up to half the periodic extent: scans all the cells of
  /// the box [p - cutoff, p + cutoff] (from a large particle into a level of small ones).
  template <class F>
  void for_each_in_box(double px, double py, double pz, double cutoff, F&& f) const;

  /// Bytes held by the grid (capacity of every buffer).
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  struct SlotRange {
    std::uint32_t begin;
    std::uint32_t end;
  };
  // Own row (first cell x-run), 2 runs in each of up to 9 other rows.
  static constexpr int kMaxRanges = 1 + 2 * 9;

  // The cells' numbers (dims, edges, origin, periods) for n particles in box.
  void set_cells(const Box& box, const GridSpec& spec, std::size_t n);
  // Cell coordinate along axis a; must agree with compute_keys (a non-finite p gives 0).
  // The GPU's key body itself (grid/grid_bodies.hpp), so that both grids put a point in one cell.
  [[nodiscard]] std::uint32_t axis_cell(double p, int a) const {
    return gpu::axis_cell(p, origin_[a], inv_edge_[a], dims_[a], inv_dims_[a], periodic_[a]);
  }
  // Throws unless 0 <= cutoff <= half of every periodic extent and, with within_cell, the cell
  // edge (the 27-cell stencil then holds every partner).
  void check_cutoff(double cutoff, bool within_cell = true) const;
  // key[i] = cell_of(p[i]) for i in r.
  void compute_keys(const double* px, const double* py, const double* pz, IndexRange r,
                    std::uint32_t* key) const;
  // Slot ranges of the cells a particle of cell c must scan. Half stencil: first the run of the
  // own row that starts at the own cell, then the neighbouring cells with a larger linear index;
  // full stencil: every neighbouring cell, own cell included. Returns the number of ranges.
  struct CellCoord {
    std::uint32_t x, y, z;
  };
  int stencil_ranges(std::size_t c, CellCoord at, bool half, SlotRange* out) const;
  // Any cell, periodic wraps and borders included.
  int stencil_ranges_general(CellCoord at, bool half, SlotRange* out) const;
  // Cells [begin, end) that worker w of `workers` owns: balanced by particle count.
  [[nodiscard]] IndexRange cells_of_worker(int workers, int w) const;

  // The active SIMD target's visit (pair_kernel.inl); GridKernels reads the grid's arrays.
  template <simd::Target>
  friend struct GridKernels;
  template <bool Periodic, class Emit>
  void visit_cells(IndexRange cells, bool half, double cutoff2, Emit& emit) const;
  template <class Emit>
  void visit(IndexRange cells, bool half, double cutoff, Emit& emit) const;
  // All cells on thread_count() workers; f(worker, pair).
  template <class F>
  void visit_parallel(double cutoff, bool half, F& f) const;

  std::size_t n_ = 0;
  std::array<std::uint32_t, 3> dims_{1, 1, 1};
  std::array<double, 3> inv_dims_{1, 1, 1};
  std::size_t cell_count_ = 1;
  std::array<double, 3> origin_{};
  std::array<double, 3> edge_{1, 1, 1};
  std::array<double, 3> inv_edge_{1, 1, 1};
  std::array<bool, 3> periodic_{};
  std::array<double, 3> period_{};      // domain extent on periodic axes, 0 elsewhere
  std::array<double, 3> inv_period_{};  // 1 / period_, 0 elsewhere
  bool any_periodic_ = false;

  AlignedVector<std::uint32_t> key_;    // cell of each input particle
  AlignedVector<std::uint32_t> order_;  // slot -> input index
  AlignedVector<std::uint32_t> start_;  // cell -> first slot; cell_count_ + 1 entries
  AlignedVector<std::uint32_t> hist_;   // per worker: counts, then write cursors
  AlignedVector<std::uint32_t> sorted_key_, next_sorted_key_;  // key of each slot (for repairs)
  AlignedVector<std::uint32_t> movers_;  // input indices of particles that changed cells
  std::array<std::uint32_t, 3> built_dims_{};  // layout of the build sorted_key_ belongs to
  std::array<double, 3> built_origin_{}, built_edge_{};
  std::size_t built_n_ = 0;
  bool keys_valid_ = false;  // sorted_key_ holds the last build's slot keys
  bool repaired_ = false;
  std::size_t movers_count_ = 0;
  /// Repairs the previous order; false (nothing changed) when too many particles moved.
  bool repair_order(const double* px, const double* py, const double* pz, double fraction);
  std::array<AlignedVector<double>, 3> pos_;  // sorted positions, padded
};

// ---------------------------------------------------------------------------------------------
// Template definitions

template <class T>
void UniformGrid::gather(std::span<const T> src, std::span<T> dst) const {
  const std::uint32_t* order = order_.data();
  parallel_for(n_, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t k = b; k < e; ++k) dst[k] = src[order[k]];
  });
}

inline int UniformGrid::stencil_ranges(std::size_t c, CellCoord at, bool half,
                                       SlotRange* out) const {
  // Fast path for the interior (no border, no wrap): a row of three cells is one range. The
  // half stencil looks at z-1 only through a periodic wrap (cell index above c).
  const std::size_t nx = dims_[0], plane = nx * dims_[1];
  if (at.x == 0 || at.x + 1 >= dims_[0] || at.y == 0 || at.y + 1 >= dims_[1] ||
      at.z + 1 >= dims_[2] || (at.z == 0 && (!half || periodic_[2])))
    return stencil_ranges_general(at, half, out);
  const std::uint32_t* s = start_.data();
  if (half) {
    out[0] = {s[c], s[c + 2]};
    const std::size_t rows[4] = {c + nx, c + plane - nx, c + plane, c + plane + nx};
    for (int r = 0; r < 4; ++r) out[1 + r] = {s[rows[r] - 1], s[rows[r] + 2]};
    return 5;
  }
  int count = 0;
  for (std::size_t z = c - plane; z <= c + plane; z += plane)
    for (std::size_t row = z - nx; row <= z + nx; row += nx) out[count++] = {s[row - 1], s[row + 2]};
  return count;
}

template <bool Periodic, class Emit>
void UniformGrid::visit_cells(IndexRange cells, bool half, double cutoff2, Emit& emit) const {
  simd::with_active_target([&](auto target) {
    GridKernels<decltype(target)::value>::template visit_cells<Periodic>(*this, cells, half, cutoff2, emit);
  });
}

template <class Emit>
void UniformGrid::visit(IndexRange cells, bool half, double cutoff, Emit& emit) const {
  const double cutoff2 = cutoff * cutoff;
  if (any_periodic_)
    visit_cells<true>(cells, half, cutoff2, emit);
  else
    visit_cells<false>(cells, half, cutoff2, emit);
}

template <class F>
void UniformGrid::for_each_pair(double cutoff, F&& f) const {
  check_cutoff(cutoff);
  visit(IndexRange{0, cell_count_}, true, cutoff, f);
}

template <class F>
void UniformGrid::for_each_near(double px, double py, double pz, double cutoff, F&& f) const {
  check_cutoff(cutoff);
  // With cutoff <= cell edge the box covers at most the 27 cells around the point.
  for_each_in_box(px, py, pz, cutoff, std::forward<F>(f));
}

template <class F>
void UniformGrid::for_each_in_box(double px, double py, double pz, double cutoff, F&& f) const {
  check_cutoff(cutoff, false);
  if (n_ == 0) return;
  const double p[3] = {px, py, pz};
  // Per axis: the first cell and the number of cells of the box (all cells at most once).
  std::int64_t first[3], count[3];
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = dims_[a];
    double lo = (p[a] - cutoff - origin_[a]) * inv_edge_[a], hi = (p[a] + cutoff - origin_[a]) * inv_edge_[a];
    if (periodic_[a]) {
      const std::int64_t c0 = static_cast<std::int64_t>(std::floor(lo)), c1 = static_cast<std::int64_t>(std::floor(hi));
      count[a] = std::min<std::int64_t>(n, c1 - c0 + 1);
      first[a] = ((c0 % n) + n) % n;
    } else {
      lo = std::clamp(lo, 0.0, double(n - 1));
      hi = std::clamp(hi, 0.0, double(n - 1));
      if (!(lo <= hi)) return;  // NaN
      first[a] = static_cast<std::int64_t>(lo);
      count[a] = static_cast<std::int64_t>(hi) - first[a] + 1;
    }
  }
  const detail::PeriodicImage image{{period_[0], period_[1], period_[2]},
                                    {inv_period_[0], inv_period_[1], inv_period_[2]}};
  detail::HitBuffer hits;
  auto flush = [&](std::uint32_t found) -> std::uint32_t {
    for (std::uint32_t k = 0; k < found; ++k)
      f(PairGeometry{kQueryPoint, hits.j[k], hits.dx[k], hits.dy[k], hits.dz[k], hits.r2[k]});
    return 0;
  };
  const double cutoff2 = cutoff * cutoff;
  const std::int64_t nx = dims_[0], ny = dims_[1], nz = dims_[2];
  std::uint32_t k = 0;
  simd::with_active_target([&](auto target) {
    using Kernels = GridKernels<decltype(target)::value>;
    auto scan_run = [&](std::size_t row, std::int64_t x0, std::int64_t x1) {  // cells x0..x1 of a row
      const std::uint32_t b = start_[row * static_cast<std::size_t>(nx) + static_cast<std::size_t>(x0)];
      const std::uint32_t e = start_[row * static_cast<std::size_t>(nx) + static_cast<std::size_t>(x1) + 1];
      if (any_periodic_)
        k = Kernels::template scan_candidates<true>(pos_[0].data(), pos_[1].data(), pos_[2].data(), p, b, e,
                                                    kQueryPoint, cutoff2, image, hits, k, flush);
      else
        k = Kernels::template scan_candidates<false>(pos_[0].data(), pos_[1].data(), pos_[2].data(), p, b, e,
                                                     kQueryPoint, cutoff2, image, hits, k, flush);
    };
    for (std::int64_t dz = 0; dz < count[2]; ++dz) {
      const std::int64_t cz = (first[2] + dz) % nz;
      for (std::int64_t dy = 0; dy < count[1]; ++dy) {
        const std::int64_t cy = (first[1] + dy) % ny;
        const auto row = static_cast<std::size_t>(cy + ny * cz);
        const std::int64_t x0 = first[0], x1 = first[0] + count[0] - 1;  // may pass the row's end
        if (x1 < nx) {
          scan_run(row, x0, x1);
        } else {  // a periodic wrap: two runs
          scan_run(row, x0, nx - 1);
          scan_run(row, 0, x1 - nx);
        }
      }
    }
  });
  flush(k);
}

template <class F>
void UniformGrid::visit_parallel(double cutoff, bool half, F& f) const {
  check_cutoff(cutoff);
  const int workers = thread_count();
  run_workers(workers, [&](int w) {
    if constexpr (std::is_invocable_v<F&, int, const NeighborBatch&>) {
      auto emit = [&f, w](const NeighborBatch& b) { f(w, b); };
      visit(cells_of_worker(workers, w), half, cutoff, emit);
    } else {
      auto emit = [&f, w](const PairGeometry& p) { f(w, p); };
      visit(cells_of_worker(workers, w), half, cutoff, emit);
    }
  });
}

template <class F>
void UniformGrid::for_each_pair_parallel(double cutoff, F&& f) const {
  visit_parallel(cutoff, true, f);
}

template <class F>
void UniformGrid::for_each_neighbor(double cutoff, F&& f) const {
  visit_parallel(cutoff, false, f);
}

template <class F>
void UniformGrid::for_each_neighbor_batch(double cutoff, F&& f) const {
  visit_parallel(cutoff, false, f);
}

}  // namespace cascade

// The pair kernel and cell visit, once per SIMD target.
#define CASCADE_SIMD_KERNELS "cascade/grid/pair_kernel.inl"
#include "cascade/core/simd_foreach_target.inl"
