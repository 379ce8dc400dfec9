// `cascade bench grid --distribution polydisperse|powerlaw`: neighbour search among spheres of
// very different sizes, through the uniform grid or the multilevel grid.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/grid/multilevel_grid.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "grid_bench.hpp"
#include "point_sets.hpp"

namespace cascade::bench {

namespace {
using Clock = std::chrono::steady_clock;

struct Spheres {
  std::vector<double> x, y, z, r;
};

// Small spheres of radius 0.5 at 1.43 per unit³ (the grid benchmark's density, cutoff 1 for two
// small spheres); the large ones take about 10 % of the volume.
Spheres make_spheres(const GridBenchOptions& o) {
  const double r0 = 0.5;
  const double side = std::cbrt(double(o.n) / kBenchDensity);
  Random rng(o.seed);
  Spheres s;
  const double big = o.ratio * r0;
  const double big_volume = 4.0 / 3.0 * std::numbers::pi * big * big * big;
  const auto large = o.distribution == "polydisperse" && o.ratio > 1.0
                         ? std::max<std::size_t>(1, static_cast<std::size_t>(0.1 * side * side * side / big_volume))
                         : 0;
  for (std::size_t i = 0; i < o.n; ++i) {
    s.x.push_back(rng.uniform(0, side));
    s.y.push_back(rng.uniform(0, side));
    s.z.push_back(rng.uniform(0, side));
    double r = r0;
    if (o.distribution == "polydisperse") {
      r = i < large ? big : r0;
    } else if (o.ratio > 1.0) {
      // Number density ∝ r^-3 on [r0, ratio r0] (equal volume per size octave).
      const double u = rng.uniform();
      r = r0 / std::sqrt(1.0 - u * (1.0 - 1.0 / (o.ratio * o.ratio)));
    }
    s.r.push_back(r);
  }
  return s;
}

double median(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

template <class F>
double seconds(F&& f) {
  const auto t0 = Clock::now();
  f();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

GridBenchResult run_sphere_bench(const GridBenchOptions& o) {
  if (o.n == 0) throw Error("bench grid: --n must be at least 1");
  if (!(o.ratio >= 1.0)) throw Error("bench grid: --ratio must be at least 1");
  if (o.broadphase != "uniform" && o.broadphase != "multilevel")
    throw Error("bench grid: --broadphase must be uniform or multilevel");
  if (o.threads > 0) set_thread_count(o.threads);
  GridBenchResult r;
  r.n = o.n;
  r.threads = thread_count();
  r.distribution = o.distribution;
  r.broadphase = o.broadphase;
  r.ratio = o.ratio;
  const Spheres s = make_spheres(o);
  const double r_max = *std::max_element(s.r.begin(), s.r.end());
  r.cutoff = 2.0 * r_max;

  struct alignas(64) Tally {
    std::uint64_t pairs = 0, candidates = 0;
  };
  std::vector<Tally> tally(static_cast<std::size_t>(r.threads));
  std::vector<double> build, pairs;
  UniformGrid uniform;
  MultilevelGrid multi;
  std::vector<double> reach(s.r.size()), sorted_r(s.r.size());
  for (std::size_t i = 0; i < reach.size(); ++i) reach[i] = 2.0 * s.r[i];
  GridSpec spec;
  spec.cell_size = r.cutoff;
  for (int round = 0; round < o.repeat; ++round) {
    std::fill(tally.begin(), tally.end(), Tally{});
    if (o.broadphase == "uniform") {
      build.push_back(seconds([&] {
        uniform.build(s.x, s.y, s.z, spec);
        uniform.gather(std::span<const double>(s.r), std::span<double>(sorted_r));
      }));
      pairs.push_back(seconds([&] {
        uniform.for_each_pair_parallel(r.cutoff, [&](int w, const PairGeometry& p) {
          Tally& t = tally[static_cast<std::size_t>(w)];
          ++t.candidates;
          const double reach2 = (sorted_r[p.i] + sorted_r[p.j]) * (sorted_r[p.i] + sorted_r[p.j]);
          t.pairs += p.r2 <= reach2 ? 1 : 0;
        });
      }));
      r.cells = uniform.cell_count();
      r.bytes_per_particle = double(uniform.memory_bytes()) / double(o.n);
    } else {
      build.push_back(seconds([&] { multi.build(s.x, s.y, s.z, reach, MultilevelSpec{}); }));
      pairs.push_back(seconds([&] {
        multi.for_each_pair_parallel([&](int w, const LevelPair&) { ++tally[static_cast<std::size_t>(w)].pairs; });
      }));
      r.cells = static_cast<std::size_t>(multi.levels());
      r.bytes_per_particle = double(multi.memory_bytes()) / double(o.n);
    }
  }
  r.pairs = 0;
  std::uint64_t candidates = 0;
  for (const Tally& t : tally) r.pairs += t.pairs, candidates += t.candidates;
  r.candidates = o.broadphase == "uniform" ? candidates : multi.candidates();
  r.build_s = median(build);
  r.pairs_s = median(pairs);
  r.rebuild_s = r.build_s;
  r.copy_s = 0;
  if (o.n <= o.brute_force_max_n) {
    PeerTiming t;
    const auto t0 = Clock::now();
    std::uint64_t found = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : found) num_threads(thread_count())
    for (std::size_t i = 0; i < o.n; ++i)
      for (std::size_t j = i + 1; j < o.n; ++j) {
        const double dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i], dz = s.z[j] - s.z[i];
        const double reach2 = (s.r[i] + s.r[j]) * (s.r[i] + s.r[j]);
        found += dx * dx + dy * dy + dz * dz <= reach2 ? 1 : 0;
      }
    t.query_s = std::chrono::duration<double>(Clock::now() - t0).count();
    t.pairs = found;
    r.peers["brute_force"] = t;
  }
  return r;
}

}  // namespace cascade::bench
