#include "peers.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "cascade/core/parallel.hpp"

#if CASCADE_HAVE_NANOFLANN
#include <nanoflann.hpp>
#endif

namespace cascade::bench {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

PeerTiming brute_force_peer(std::span<const double> x, std::span<const double> y,
                            std::span<const double> z, double cutoff) {
  const std::size_t n = x.size();
  const double c2 = cutoff * cutoff;
  const auto t0 = Clock::now();
  std::uint64_t pairs = 0;
  // Dynamic schedule: row i has n - i - 1 partners.
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : pairs) num_threads(thread_count())
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t local = 0;
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      local += (dx * dx + dy * dy + dz * dz <= c2) ? 1 : 0;
    }
    pairs += local;
  }
  return {0.0, seconds_since(t0), pairs};
}

#if CASCADE_HAVE_NANOFLANN
namespace {
struct SoaCloud {
  std::span<const double> x, y, z;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return x.size(); }
  [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return dim == 0 ? x[i] : (dim == 1 ? y[i] : z[i]);
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, SoaCloud>,
                                                 SoaCloud, 3, std::size_t>;

// Counts the points after `self` within the radius: each pair once, nothing stored.
// nanoflann only offers points closer than worstDist(), so the bound sits one ulp above the
// squared cutoff and addPoint applies the inclusive test.
struct CountAfter {
  double radius2;
  double bound;
  std::size_t self;
  std::uint64_t count = 0;
  [[nodiscard]] std::size_t size() const { return count; }
  [[nodiscard]] bool full() const { return true; }
  bool addPoint(double d2, std::size_t index) {
    if (d2 <= radius2 && index > self) ++count;
    return true;
  }
  [[nodiscard]] double worstDist() const { return bound; }
};

PeerTiming nanoflann_run(const SoaCloud& cloud, double cutoff) {
  const auto t0 = Clock::now();
  Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  const double build_s = seconds_since(t0);
  const auto t1 = Clock::now();
  const std::size_t n = cloud.x.size();
  std::uint64_t pairs = 0;
  const nanoflann::SearchParams params(32, 0.0f, false);
  const double radius2 = cutoff * cutoff;
  const double bound = std::nextafter(radius2, std::numeric_limits<double>::infinity());
#pragma omp parallel for schedule(static) reduction(+ : pairs) num_threads(thread_count())
  for (std::size_t i = 0; i < n; ++i) {
    const double q[3] = {cloud.x[i], cloud.y[i], cloud.z[i]};
    CountAfter found{radius2, bound, i};
    tree.findNeighbors(found, q, params);
    pairs += found.count;
  }
  return {build_s, seconds_since(t1), pairs};
}
}  // namespace
#endif

std::optional<PeerTiming> nanoflann_peer(std::span<const double> x, std::span<const double> y,
                                         std::span<const double> z, double cutoff,
                                         bool presorted) {
#if CASCADE_HAVE_NANOFLANN
  if (!presorted) return nanoflann_run(SoaCloud{x, y, z}, cutoff);
  // Reorder the points as the tree stores them, then time a fresh build and the queries.
  const SoaCloud given{x, y, z};
  Tree tree(3, given, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  const std::size_t n = x.size();
  std::vector<double> sx(n), sy(n), sz(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = tree.vAcc[k];
    sx[k] = x[i];
    sy[k] = y[i];
    sz[k] = z[i];
  }
  return nanoflann_run(SoaCloud{sx, sy, sz}, cutoff);
#else
  (void)x, (void)y, (void)z, (void)cutoff, (void)presorted;
  return std::nullopt;
#endif
}

PeerTiming simple_cell_list_peer(std::span<const double> x, std::span<const double> y,
                                 std::span<const double> z, double cutoff) {
  const std::size_t n = x.size();
  const auto t0 = Clock::now();
  double lo[3] = {x[0], y[0], z[0]}, hi[3] = {x[0], y[0], z[0]};
  for (std::size_t i = 0; i < n; ++i) {
    lo[0] = std::min(lo[0], x[i]), hi[0] = std::max(hi[0], x[i]);
    lo[1] = std::min(lo[1], y[i]), hi[1] = std::max(hi[1], y[i]);
    lo[2] = std::min(lo[2], z[i]), hi[2] = std::max(hi[2], z[i]);
  }
  long d[3];
  for (int a = 0; a < 3; ++a) d[a] = std::max(1L, static_cast<long>((hi[a] - lo[a]) / cutoff));
  auto coord = [&](double p, int a) {
    return std::clamp(static_cast<long>((p - lo[a]) / cutoff), 0L, d[a] - 1);
  };
  const std::size_t cells = static_cast<std::size_t>(d[0] * d[1] * d[2]);
  std::vector<std::uint32_t> cell(n), count(cells + 1, 0), sorted(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = static_cast<std::uint32_t>(coord(x[i], 0) + d[0] * (coord(y[i], 1) + d[1] * coord(z[i], 2)));
    ++count[cell[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) count[c + 1] += count[c];
  std::vector<std::uint32_t> cursor(count.begin(), count.end() - 1);
  for (std::size_t i = 0; i < n; ++i) sorted[cursor[cell[i]]++] = static_cast<std::uint32_t>(i);
  const double build_s = seconds_since(t0);

  const auto t1 = Clock::now();
  const double c2 = cutoff * cutoff;
  std::uint64_t pairs = 0;
  for (long cz = 0; cz < d[2]; ++cz)
    for (long cy = 0; cy < d[1]; ++cy)
      for (long cx = 0; cx < d[0]; ++cx) {
        const long c = cx + d[0] * (cy + d[1] * cz);
        for (long oz = -1; oz <= 1; ++oz)
          for (long oy = -1; oy <= 1; ++oy)
            for (long ox = -1; ox <= 1; ++ox) {
              const long nx = cx + ox, ny = cy + oy, nz = cz + oz;
              if (nx < 0 || ny < 0 || nz < 0 || nx >= d[0] || ny >= d[1] || nz >= d[2]) continue;
              const long o = nx + d[0] * (ny + d[1] * nz);
              if (o < c) continue;  // half stencil: each cell pair once
              for (std::uint32_t a = count[c]; a < count[c + 1]; ++a) {
                const std::uint32_t i = sorted[a];
                for (std::uint32_t b = (o == c ? a + 1 : count[o]); b < count[o + 1]; ++b) {
                  const std::uint32_t j = sorted[b];
                  const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
                  pairs += (dx * dx + dy * dy + dz * dz <= c2) ? 1 : 0;
                }
              }
            }
      }
  return {build_s, seconds_since(t1), pairs};
}

}  // namespace cascade::bench
