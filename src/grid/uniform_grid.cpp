#include "cascade/grid/uniform_grid.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

#include "cascade/core/error.hpp"

namespace cascade {

Box bounding_box(std::span<const double> x, std::span<const double> y, std::span<const double> z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kMax = std::numeric_limits<double>::max();
  double lo0 = kInf, lo1 = kInf, lo2 = kInf, hi0 = -kInf, hi1 = -kInf, hi2 = -kInf;
  const std::size_t n = x.size();
  const double* px = x.data();
  const double* py = y.data();
  const double* pz = z.data();
#pragma omp parallel for simd reduction(min : lo0, lo1, lo2) reduction(max : hi0, hi1, hi2) \
    num_threads(thread_count()) if (n > 65536)
  for (std::size_t i = 0; i < n; ++i) {
    const double a = px[i], b = py[i], c = pz[i];
    const bool fa = std::abs(a) <= kMax, fb = std::abs(b) <= kMax, fc = std::abs(c) <= kMax;
    lo0 = fa && a < lo0 ? a : lo0, hi0 = fa && a > hi0 ? a : hi0;
    lo1 = fb && b < lo1 ? b : lo1, hi1 = fb && b > hi1 ? b : hi1;
    lo2 = fc && c < lo2 ? c : lo2, hi2 = fc && c > hi2 ? c : hi2;
  }
  Box box{{lo0, lo1, lo2}, {hi0, hi1, hi2}};
  for (int a = 0; a < 3; ++a)
    if (box.min[a] > box.max[a]) box.min[a] = 0.0, box.max[a] = 1.0;
  return box;
}

namespace {

// Cells along one axis for a cell edge of at least `cell`: floor(extent / cell), at least 1.
std::uint64_t cells_along(double extent, double cell) {
  const double c = std::floor(extent / cell);
  if (!(c >= 1.0)) return 1;
  return c > 1e9 ? std::uint64_t{1000000000} : static_cast<std::uint64_t>(c);
}

// Sorted, distinct neighbour cells of cell c along one axis (c-1, c, c+1; clipped or wrapped).
int axis_neighbours(std::uint32_t c, std::uint32_t n, bool periodic, std::uint32_t out[3]) {
  int count = 0;
  auto add = [&](std::uint32_t v) {
    for (int k = 0; k < count; ++k)
      if (out[k] == v) return;
    out[count++] = v;
  };
  if (c > 0)
    add(c - 1);
  else if (periodic)
    add(n - 1);
  add(c);
  if (c + 1 < n)
    add(c + 1);
  else if (periodic)
    add(0);
  std::sort(out, out + count);
  return count;
}

}  // namespace

void UniformGrid::set_cells(const Box& box, const GridSpec& spec, std::size_t n) {
  // Dimensions: cells of edge >= cell_size; enlarge the cells while there are too many.
  const std::size_t max_cells =
      spec.max_cells > 0 ? spec.max_cells : std::max<std::size_t>(8 * n, 4096);
  double cell = spec.cell_size;
  std::array<std::uint64_t, 3> dims{};
  for (;;) {
    for (int a = 0; a < 3; ++a) dims[a] = cells_along(box.max[a] - box.min[a], cell);
    const double total = double(dims[0]) * double(dims[1]) * double(dims[2]);
    if (total <= double(max_cells)) break;
    cell *= std::max(1.01, std::cbrt(total / double(max_cells)));
  }
  for (int a = 0; a < 3; ++a) {
    const double extent = box.max[a] - box.min[a];
    dims_[a] = static_cast<std::uint32_t>(dims[a]);
    inv_dims_[a] = 1.0 / double(dims_[a]);
    origin_[a] = box.min[a];
    edge_[a] = std::max(extent / double(dims_[a]), cell);
    if (spec.periodic[a]) edge_[a] = extent / double(dims_[a]);
    inv_edge_[a] = 1.0 / edge_[a];
    periodic_[a] = spec.periodic[a];
    period_[a] = spec.periodic[a] ? extent : 0.0;
    inv_period_[a] = spec.periodic[a] ? 1.0 / extent : 0.0;
  }
}

gpu::GridLayout UniformGrid::layout_for(const Box& box, const GridSpec& spec, std::size_t n) {
  UniformGrid g;
  g.set_cells(box, spec, n);
  return g.layout();
}

void UniformGrid::build(std::span<const double> x, std::span<const double> y,
                        std::span<const double> z, const GridSpec& spec) {
  // The SIMD target is chosen here, before any traversal's worker threads ask for it: a
  // CASCADE_SIMD the CPU cannot honour is reported as an error here, not thrown in a thread.
  (void)simd::active_target();
  const std::size_t n = x.size();
  if (y.size() != n || z.size() != n)
    throw Error("grid: x, y and z must hold the same number of particles");
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw Error("grid: at most 4294967294 particles, got " + std::to_string(n));
  if (!(spec.cell_size > 0.0) || !std::isfinite(spec.cell_size))
    throw Error("grid: cell size must be a positive finite number, got " +
                std::to_string(spec.cell_size));
  for (int a = 0; a < 3; ++a) {
    if (spec.periodic[a] && !spec.domain)
      throw Error("grid: a periodic axis needs a fixed domain");
  }
  const Box box = spec.domain ? *spec.domain : bounding_box(x, y, z);
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(box.min[a]) || !std::isfinite(box.max[a]) || box.max[a] < box.min[a])
      throw Error("grid: the domain must be finite with min <= max on every axis");
    if (spec.periodic[a] && !(box.max[a] > box.min[a]))
      throw Error("grid: a periodic axis needs a domain of positive extent");
  }

  set_cells(box, spec, n);
  any_periodic_ = periodic_[0] || periodic_[1] || periodic_[2];
  cell_count_ = std::size_t{dims_[0]} * dims_[1] * dims_[2];
  n_ = n;

  const int workers = thread_count();
  const std::size_t cells = cell_count_;
  resize_for_overwrite(key_, n);
  resize_for_overwrite(order_, n);
  resize_for_overwrite(start_, cells + 1);
  resize_for_overwrite(hist_, cells * static_cast<std::size_t>(workers));
  // Sorted positions are padded by one cache line so SIMD loads may run past the last slot.
  constexpr std::size_t kPad = kCacheLine / sizeof(double);
  for (auto& p : pos_) resize_for_overwrite(p, n + kPad);

  const double* px = x.data();
  const double* py = y.data();
  const double* pz = z.data();
  std::uint32_t* key = key_.data();
  std::uint32_t* order = order_.data();
  std::uint32_t* start = start_.data();
  std::uint32_t* hist = hist_.data();
  double* sx = pos_[0].data();
  double* sy = pos_[1].data();
  double* sz = pos_[2].data();
  constexpr double far = std::numeric_limits<double>::max();
  auto gather_positions = [&] {
    // Sequential writes; the reads follow the old order (sequential too on a nearly sorted
    // input, a simulation's steady state). Measured faster than scattering the positions along
    // with the indices on a random input.
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t k = b; k < e; ++k) {
        const std::uint32_t i = order[k];
        sx[k] = px[i];
        sy[k] = py[i];
        sz[k] = pz[i];
      }
    });
    for (std::size_t k = n; k < n + kPad; ++k) sx[k] = sy[k] = sz[k] = far;
  };
  // The slot keys a later repair needs, kept only when repairs are asked for.
  const bool keep_keys = spec.previous_order;
  if (keep_keys) {
    resize_for_overwrite(sorted_key_, n);
    resize_for_overwrite(next_sorted_key_, n);
  }
  repaired_ = false;
  movers_count_ = 0;
  const double fraction = spec.adaptive_fraction < 0 ? kAdaptiveCrossover : spec.adaptive_fraction;
  const bool same_layout = spec.previous_order && keys_valid_ && fraction > 0 && n == built_n_ &&
                           dims_ == built_dims_ && origin_ == built_origin_ && edge_ == built_edge_;
  built_dims_ = dims_, built_origin_ = origin_, built_edge_ = edge_, built_n_ = n;
  keys_valid_ = keep_keys;  // set below: the slot keys of this build (repair or full sort)
  if (same_layout && n > 0) {
    if (repair_order(px, py, pz, fraction)) {
      gather_positions();
      return;
    }
  }

  // Every worker owns a contiguous chunk of particles and a histogram; the counting sort is
  // stable, so the sorted order does not depend on the number of workers.
  std::uint64_t block_sum[256];  // per worker: particles in its block of cells
  const int blocks = std::min(workers, 256);
  run_workers(workers, [&](int w) {
    std::uint32_t* h = hist + static_cast<std::size_t>(w) * cells;
    std::memset(h, 0, cells * sizeof(std::uint32_t));
    const IndexRange r = chunk_of(n, workers, w);
    compute_keys(px, py, pz, r, key);
    for (std::size_t i = r.begin; i < r.end; ++i) ++h[key[i]];
  });
  // Exclusive scan over (cell, worker): start[c] and each worker's write cursor in cell c.
  run_workers(blocks, [&](int b) {
    const IndexRange cr = chunk_of(cells, blocks, b);
    std::uint64_t sum = 0;
    for (std::size_t c = cr.begin; c < cr.end; ++c)
      for (int w = 0; w < workers; ++w) sum += hist[static_cast<std::size_t>(w) * cells + c];
    block_sum[b] = sum;
  });
  std::uint64_t acc = 0;
  for (int b = 0; b < blocks; ++b) {
    const std::uint64_t s = block_sum[b];
    block_sum[b] = acc;
    acc += s;
  }
  run_workers(blocks, [&](int b) {
    const IndexRange cr = chunk_of(cells, blocks, b);
    auto offset = static_cast<std::uint32_t>(block_sum[b]);
    for (std::size_t c = cr.begin; c < cr.end; ++c) {
      start[c] = offset;
      for (int w = 0; w < workers; ++w) {
        std::uint32_t& h = hist[static_cast<std::size_t>(w) * cells + c];
        const std::uint32_t count = h;
        h = offset;
        offset += count;
      }
    }
  });
  start[cells] = static_cast<std::uint32_t>(n);
  run_workers(workers, [&](int w) {
    std::uint32_t* cursor = hist + static_cast<std::size_t>(w) * cells;
    const IndexRange r = chunk_of(n, workers, w);
    for (std::size_t i = r.begin; i < r.end; ++i) order[cursor[key[i]]++] = static_cast<std::uint32_t>(i);
  });
  if (keep_keys) {
    std::uint32_t* sorted_key = sorted_key_.data();
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t k = b; k < e; ++k) sorted_key[k] = key[order[k]];
    });
  }
  gather_positions();
}

bool UniformGrid::repair_order(const double* px, const double* py, const double* pz, double fraction) {
  // Input order = the previous sorted order. Movers: particles whose cell differs from the one
  // their slot had; the others still appear in key order. Every pass runs on all workers and
  // the passes are fused (keys with the mover count, the merge with the cell starts): a serial
  // merge made the repair slower than the parallel counting sort at any mover fraction.
  const std::size_t n = n_;
  std::uint32_t* key = key_.data();
  const std::uint32_t* old_key = sorted_key_.data();
  const int workers = std::min(workers_for(n), 256);
  std::size_t first_mover[257] = {};  // per input chunk: movers before it, then the total
  run_workers(workers, [&](int w) {
    const IndexRange r = chunk_of(n, workers, w);
    std::size_t c = 0;
    constexpr std::size_t kBlock = 2048;  // keys still in L1 when counted
    for (std::size_t b = r.begin; b < r.end; b += kBlock) {
      const std::size_t e = std::min(r.end, b + kBlock);
      compute_keys(px, py, pz, IndexRange{b, e}, key);
      for (std::size_t i = b; i < e; ++i) c += key[i] != old_key[i];
    }
    first_mover[w + 1] = c;
  });
  for (int w = 0; w < workers; ++w) first_mover[w + 1] += first_mover[w];
  const std::size_t m = first_mover[workers];
  movers_count_ = m;
  if (double(m) > fraction * double(n)) return false;
  std::uint32_t* order = order_.data();
  repaired_ = true;
  if (m == 0) {
    // Nothing moved: the order is the input's, the slot keys and cell starts are the last build's.
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t k = b; k < e; ++k) order[k] = static_cast<std::uint32_t>(k);
    });
    return true;
  }
  // Room for the most movers a repair may have, once: later repairs allocate nothing.
  movers_.reserve(static_cast<std::size_t>(fraction * double(n)) + 1);
  resize_for_overwrite(movers_, m);
  std::uint32_t* mov = movers_.data();
  run_workers(workers, [&](int w) {
    const IndexRange r = chunk_of(n, workers, w);
    std::size_t at = first_mover[w];
    for (std::size_t i = r.begin; i < r.end && at < first_mover[w + 1]; ++i)
      if (key[i] != old_key[i]) mov[at++] = static_cast<std::uint32_t>(i);
  });
  // The order of a stable counting sort is (key, input index): movers sorted by it, merged with
  // the non-movers (already in it) give exactly that order.
  auto before = [&](std::uint32_t a, std::uint32_t kb, std::uint32_t b) { return key[a] != kb ? key[a] < kb : a < b; };
  std::sort(mov, mov + m, [&](std::uint32_t a, std::uint32_t b) { return before(a, key[b], b); });
  // Each input chunk merges its non-movers with the movers that fall between its first
  // non-mover and the next chunk's: split[w], by binary search; chunk 0 takes the movers
  // before every non-mover, the last those after.
  std::size_t split[257];
  split[0] = 0, split[workers] = m;
  for (int w = 1; w < workers; ++w) {
    std::size_t f = chunk_of(n, workers, w).begin;
    while (f < n && key[f] != old_key[f]) ++f;
    split[w] = f == n ? m
                      : static_cast<std::size_t>(std::partition_point(mov, mov + m, [&](std::uint32_t a) {
                          return before(a, key[f], static_cast<std::uint32_t>(f));
                        }) - mov);
  }
  // Cell starts on the way: cell c's start is the first slot whose key is at least c, written
  // by whichever chunk emits that slot (the chunks' outputs are disjoint and in key order).
  // Non-movers go in runs: a run of consecutive input slots [a, e) lands on slots shifted by
  // δ = k - a, and the cells that start strictly inside it started inside it before, so their
  // starts move by δ in place (the start array still holds the last build's).
  std::uint32_t* new_key = next_sorted_key_.data();
  std::uint32_t* start = start_.data();
  run_workers(workers, [&](int w) {
    const IndexRange r = chunk_of(n, workers, w);
    std::size_t next = split[w];
    const std::size_t last = split[w + 1];
    std::size_t k = (r.begin - first_mover[w]) + split[w];  // non-movers and movers before this chunk's
    // The key of the slot before k: the larger of the last earlier mover's and the last earlier
    // non-mover's (keys do not decrease along the slots); none at slot 0.
    std::size_t from = 0;
    if (k > 0) {
      std::uint32_t prev = split[w] > 0 ? key[mov[split[w] - 1]] : 0;
      std::size_t i0 = r.begin;
      while (i0 > 0 && key[i0 - 1] != old_key[i0 - 1]) --i0;
      if (i0 > 0) prev = std::max(prev, key[i0 - 1]);
      from = std::size_t{prev} + 1;
    }
    auto emit = [&](std::uint32_t index) {
      const std::uint32_t kk = key[index];
      for (std::size_t c = from; c <= kk; ++c) start[c] = static_cast<std::uint32_t>(k);
      from = std::size_t{kk} + 1;
      new_key[k] = kk;
      order[k++] = index;
    };
    auto copy_run = [&](std::size_t a, std::size_t e) {
      const std::uint32_t ka = key[a], ke = key[e - 1];
      for (std::size_t c = from; c <= ka; ++c) start[c] = static_cast<std::uint32_t>(k);
      const auto shift = static_cast<std::uint32_t>(k - a);  // modulo 2^32: slots fit in 32 bits
      for (std::size_t c = std::size_t{ka} + 1; c <= ke; ++c) start[c] += shift;
      for (std::size_t t = a; t < e; ++t) order[k + (t - a)] = static_cast<std::uint32_t>(t);
      std::copy(key + a, key + e, new_key + k);
      k += e - a;
      from = std::size_t{ke} + 1;
    };
    std::size_t i = r.begin;
    while (i < r.end) {
      if (key[i] != old_key[i]) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < r.end && key[j] == old_key[j]) ++j;
      while (i < j) {
        while (next < last && before(mov[next], key[i], static_cast<std::uint32_t>(i))) emit(mov[next++]);
        // The run's prefix that comes before the next mover.
        std::size_t e = j;
        if (next < last) {
          const std::uint32_t mv = mov[next];
          std::size_t lo = i + 1, hi = j;  // mv is not before i
          while (lo < hi) {
            const std::size_t mid = lo + (hi - lo) / 2;
            if (before(mv, key[mid], static_cast<std::uint32_t>(mid))) hi = mid;
            else lo = mid + 1;
          }
          e = lo;
        }
        copy_run(i, e);
        i = e;
      }
    }
    while (next < last) emit(mov[next++]);
  });
  // Cells after the last slot's key start at n.
  const std::size_t tail = std::size_t{new_key[n - 1]} + 1;
  for (std::size_t c = tail; c <= cell_count_; ++c) start[c] = static_cast<std::uint32_t>(n);
  std::swap(sorted_key_, next_sorted_key_);
  return true;
}

namespace {
// One axis of axis_cell, with selects only, so that the key loop vectorises. GCC does not
// vectorise floor (it may trap), so open axes, which need none, get a loop of their own. A
// non-finite coordinate lands in cell 0.
template <bool Wrap>
inline std::int32_t axis_key(double p, double origin, double inv_edge, double cells,
                             double inv_cells, double top, double wrap) {
  double t = (p - origin) * inv_edge;
  if constexpr (Wrap) t -= wrap * cells * std::floor(t * inv_cells);  // wrap: 1 periodic, 0 open
  t = t > 0.0 ? t : 0.0;  // NaN -> 0
  t = t < top ? t : top;
  return static_cast<std::int32_t>(t);  // signed converts in SIMD; t < 2^31 (cell cap)
}

template <bool Wrap>
void keys_of(const double* __restrict px, const double* __restrict py,
             const double* __restrict pz, std::size_t begin, std::size_t end,
             std::uint32_t* __restrict key, const double (&m)[3][6], std::int32_t nx,
             std::int32_t nxy) {
  const double ox = m[0][0], ex = m[0][1], cx = m[0][2], ix = m[0][3], tx = m[0][4], wx = m[0][5];
  const double oy = m[1][0], ey = m[1][1], cy = m[1][2], iy = m[1][3], ty = m[1][4], wy = m[1][5];
  const double oz = m[2][0], ez = m[2][1], cz = m[2][2], iz = m[2][3], tz = m[2][4], wz = m[2][5];
#pragma omp simd
  for (std::size_t i = begin; i < end; ++i)
    key[i] = static_cast<std::uint32_t>(axis_key<Wrap>(px[i], ox, ex, cx, ix, tx, wx) +
                                        nx * axis_key<Wrap>(py[i], oy, ey, cy, iy, ty, wy) +
                                        nxy * axis_key<Wrap>(pz[i], oz, ez, cz, iz, tz, wz));
}
}  // namespace

void UniformGrid::compute_keys(const double* px, const double* py, const double* pz,
                               IndexRange r, std::uint32_t* key) const {
  double m[3][6];
  for (int a = 0; a < 3; ++a) {
    const double cells = dims_[a];
    m[a][0] = origin_[a], m[a][1] = inv_edge_[a], m[a][2] = cells, m[a][3] = inv_dims_[a];
    m[a][4] = cells - 1.0, m[a][5] = periodic_[a] ? 1.0 : 0.0;
  }
  const auto nx = static_cast<std::int32_t>(dims_[0]);
  const auto nxy = static_cast<std::int32_t>(dims_[0] * dims_[1]);
  if (any_periodic_)
    keys_of<true>(px, py, pz, r.begin, r.end, key, m, nx, nxy);
  else
    keys_of<false>(px, py, pz, r.begin, r.end, key, m, nx, nxy);
}

void UniformGrid::check_cutoff(double cutoff, bool within_cell) const {
  if (!(cutoff >= 0.0) || !std::isfinite(cutoff))
    throw Error("grid: the cutoff must be a finite number >= 0, got " + std::to_string(cutoff));
  for (int a = 0; a < 3; ++a) {
    const char axis = static_cast<char>('x' + a);
    if (within_cell && cutoff > edge_[a] * (1.0 + 1e-12) && dims_[a] > 1)
      throw Error(std::string("grid: cutoff ") + std::to_string(cutoff) +
                  " exceeds the cell edge " + std::to_string(edge_[a]) + " along " + axis +
                  "; build the grid with cell_size >= cutoff");
    if (periodic_[a] && 2.0 * cutoff > period_[a])
      throw Error(std::string("grid: cutoff ") + std::to_string(cutoff) +
                  " exceeds half the periodic extent " + std::to_string(period_[a]) +
                  " along " + axis + " (minimum image would be ambiguous)");
  }
}

int UniformGrid::stencil_ranges_general(CellCoord at, bool half, SlotRange* out) const {
  const std::uint32_t nx = dims_[0], ny = dims_[1];
  const std::uint32_t cx = at.x, cy = at.y, cz = at.z;
  const std::size_t c = cx + std::size_t{nx} * (cy + std::size_t{ny} * cz);
  std::uint32_t xs[3], ys[3], zs[3];
  const int nxs = axis_neighbours(cx, nx, periodic_[0], xs);
  const int nys = axis_neighbours(cy, ny, periodic_[1], ys);
  const int nzs = axis_neighbours(cz, dims_[2], periodic_[2], zs);
  const std::size_t own_row = cy + std::size_t{ny} * cz;

  int count = 0;
  if (half) {
    // First range: the own cell and the cells right after it in its row.
    std::uint32_t last = cx;
    int k = 0;
    while (k < nxs && xs[k] <= cx) ++k;
    while (k < nxs && xs[k] == last + 1) last = xs[k++];
    out[count++] = {start_[c], start_[own_row * nx + last + 1]};
    // Cells of the own row further on (a periodic wrap).
    while (k < nxs) {
      const std::uint32_t first = xs[k];
      last = first;
      ++k;
      while (k < nxs && xs[k] == last + 1) last = xs[k++];
      out[count++] = {start_[own_row * nx + first], start_[own_row * nx + last + 1]};
    }
  }
  for (int iz = 0; iz < nzs; ++iz) {
    for (int iy = 0; iy < nys; ++iy) {
      const std::size_t row = ys[iy] + std::size_t{ny} * zs[iz];
      if (half && row <= own_row) continue;  // the own row was handled above
      // Consecutive cells of a row are consecutive in memory: merge them into one range.
      for (int k = 0; k < nxs;) {
        const std::uint32_t first = xs[k];
        std::uint32_t last = first;
        ++k;
        while (k < nxs && xs[k] == last + 1) last = xs[k++];
        out[count++] = {start_[row * nx + first], start_[row * nx + last + 1]};
      }
    }
  }
  return count;
}

IndexRange UniformGrid::cells_of_worker(int workers, int w) const {
  // The worker's chunk of slots, widened to whole cells: a cell belongs to the worker whose
  // chunk holds the cell's first slot (empty cells go with the next non-empty one).
  const IndexRange slots = chunk_of(n_, workers, w);
  const std::uint32_t* s = start_.data();
  auto first_cell_at_or_after = [&](std::size_t slot) -> std::size_t {
    if (slot >= n_) return cell_count_;
    // First cell whose start >= slot.
    return static_cast<std::size_t>(std::lower_bound(s, s + cell_count_, slot) - s);
  };
  const std::size_t b = w == 0 ? 0 : first_cell_at_or_after(slots.begin);
  const std::size_t e = w == workers - 1 ? cell_count_ : first_cell_at_or_after(slots.end);
  return {b, std::max(b, e)};
}

std::size_t UniformGrid::memory_bytes() const {
  std::size_t bytes = (key_.capacity() + order_.capacity() + start_.capacity() + hist_.capacity() +
                       sorted_key_.capacity() + next_sorted_key_.capacity() + movers_.capacity()) *
                      sizeof(std::uint32_t);
  for (const auto& p : pos_) bytes += p.capacity() * sizeof(double);
  return bytes;
}

}  // namespace cascade
