#include "grid_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "point_sets.hpp"
#include "timing.hpp"

namespace cascade::bench {

namespace {

// Per-worker accumulator on its own cache line: what a force loop's per-thread buffer costs.
struct alignas(64) PairTally {
  std::uint64_t pairs = 0;
  double sum_r2 = 0;
};

}  // namespace

bool GridBenchResult::pairs_agree() const {
  return std::all_of(peers.begin(), peers.end(),
                     [&](const auto& p) { return p.second.pairs == pairs; });
}

GridBenchResult run_grid_bench(const GridBenchOptions& o) {
  if (o.distribution == "polydisperse" || o.distribution == "powerlaw") return run_sphere_bench(o);
  if (o.n == 0) throw Error("bench grid: --n must be at least 1");
  if (o.repeat < 1) throw Error("bench grid: --repeat must be at least 1");
  if (o.threads < 0) throw Error("bench grid: --threads must be at least 1");
  if (o.threads > 0) set_thread_count(o.threads);

  GridBenchResult r;
  r.n = o.n;
  r.threads = thread_count();
  r.distribution = o.distribution;
  r.cutoff = 1.0;
  const PointCloud points = make_points(o.distribution, o.n, r.cutoff, kBenchDensity, o.seed);

  GridSpec spec;
  spec.cell_size = r.cutoff;
  const std::span<const double> x = points.x, y = points.y, z = points.z;
  UniformGrid grid;
  grid.build(x, y, z, spec);  // warm-up: buffers reach capacity, pages are touched
  r.cells = grid.cell_count();
  // Steady state: the points already in grid order, as after the previous step's sort.
  std::vector<double> sx(grid.sorted_x(), grid.sorted_x() + o.n);
  std::vector<double> sy(grid.sorted_y(), grid.sorted_y() + o.n);
  std::vector<double> sz(grid.sorted_z(), grid.sorted_z() + o.n);
  UniformGrid steady;
  steady.build(sx, sy, sz, spec);
  std::vector<std::vector<double>> src(6, std::vector<double>(o.n, 1.0)), dst = src;

  // Every measurement once per round, rounds repeated: the machine's noise hits all alike.
  const int threads = r.threads;
  std::vector<PairTally> tally(static_cast<std::size_t>(threads));
  std::vector<double> build, rebuild, pairs, copy, build1, pairs1;
  auto seconds = [](auto&& f) { return seconds_of(f); };
  auto visit_pairs = [&] {
    std::fill(tally.begin(), tally.end(), PairTally{});
    grid.for_each_pair_parallel(r.cutoff, [&](int w, const PairGeometry& p) {
      PairTally& t = tally[static_cast<std::size_t>(w)];
      ++t.pairs;
      t.sum_r2 += p.r2;
    });
  };
  for (int round = 0; round < o.repeat; ++round) {
    set_thread_count(threads);
    build.push_back(seconds([&] { grid.build(x, y, z, spec); }));
    rebuild.push_back(seconds([&] { steady.build(sx, sy, sz, spec); }));
    pairs.push_back(seconds(visit_pairs));
    // Bandwidth floor: copy six arrays (position and velocity) once, on the same threads.
    copy.push_back(seconds([&] {
      parallel_for(o.n, [&](std::size_t b, std::size_t e, int) {
        for (int a = 0; a < 6; ++a)
          std::memcpy(dst[a].data() + b, src[a].data() + b, (e - b) * sizeof(double));
      });
    }));
  }
  // One thread after all rounds on `threads`: switching the OpenMP team size back and forth
  // between timings was measured to slow the multi-threaded timings down by half.
  if (threads > 1) {
    set_thread_count(1);
    for (int round = 0; round < o.repeat; ++round) {
      build1.push_back(seconds([&] { grid.build(x, y, z, spec); }));
      pairs1.push_back(seconds(visit_pairs));
    }
  }
  set_thread_count(threads);
  if (o.movers >= 0) {
    // The points sorted for a fixed domain (a simulation's grid), then a fraction of them moved
    // to random places, in the same (previous) order.
    GridSpec fixed = spec;
    fixed.domain = Box{{0, 0, 0}, {points.side, points.side, points.side}};
    UniformGrid sorter;
    sorter.build(x, y, z, fixed);
    std::vector<double> px(sorter.sorted_x(), sorter.sorted_x() + o.n);
    std::vector<double> py(sorter.sorted_y(), sorter.sorted_y() + o.n);
    std::vector<double> pz(sorter.sorted_z(), sorter.sorted_z() + o.n);
    std::vector<double> mx = px, my = py, mz = pz;
    Random rng(o.seed + 99);
    for (std::size_t i = 0; i < o.n; ++i)
      if (rng.uniform() < o.movers)
        mx[i] = rng.uniform(0, points.side), my[i] = rng.uniform(0, points.side), mz[i] = rng.uniform(0, points.side);
    GridSpec repair = fixed;
    repair.previous_order = true;
    repair.adaptive_fraction = 1.0;  // always repair: the crossover is what is measured
    UniformGrid a, b;
    std::vector<double> ta, tb;
    for (int round = 0; round < o.repeat; ++round) {
      a.build(px, py, pz, repair);  // the previous step's build
      ta.push_back(seconds([&] { a.build(mx, my, mz, repair); }));
      b.build(px, py, pz, fixed);
      tb.push_back(seconds([&] { b.build(mx, my, mz, fixed); }));
    }
    if (!a.last_build_repaired()) throw Error("bench grid: the repair path was not taken");
    r.movers = double(a.last_movers()) / double(o.n);
    r.repair_s = median(ta);
    r.full_sort_s = median(tb);
  }
  grid.build(x, y, z, spec);
  visit_pairs();
  for (const PairTally& t : tally) r.pairs += t.pairs;
  r.build_s = median(build);
  r.rebuild_s = median(rebuild);
  r.pairs_s = median(pairs);
  r.copy_s = median(copy);
  if (threads > 1) r.one_thread_total_s = median(build1) + median(pairs1);
  r.bytes_per_particle = double(grid.memory_bytes()) / double(o.n);

  if (o.n <= o.brute_force_max_n) r.peers["brute_force"] = brute_force_peer(x, y, z, r.cutoff);
  if (o.peers) {
    if (auto t = nanoflann_peer(x, y, z, r.cutoff, false)) r.peers["nanoflann"] = *t;
    if (auto t = nanoflann_peer(x, y, z, r.cutoff, true)) r.peers["nanoflann_sorted"] = *t;
    r.peers["simple_cell_list"] = simple_cell_list_peer(x, y, z, r.cutoff);
  }
  return r;
}

std::string to_json(const GridBenchResult& r) {
  auto number = [](double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  std::string s = "{";
  s += "\"n\": " + std::to_string(r.n);
  s += ", \"threads\": " + std::to_string(r.threads);
  s += ", \"distribution\": \"" + r.distribution + "\"";
  s += ", \"cutoff\": " + number(r.cutoff);
  s += ", \"cells\": " + std::to_string(r.cells);
  s += ", \"pairs\": " + std::to_string(r.pairs);
  s += ", \"build_s\": " + number(r.build_s);
  s += ", \"rebuild_s\": " + number(r.rebuild_s);
  if (r.movers >= 0) {
    s += ", \"movers\": " + number(r.movers);
    s += ", \"repair_s\": " + number(r.repair_s);
    s += ", \"full_sort_s\": " + number(r.full_sort_s);
  }
  s += ", \"pairs_s\": " + number(r.pairs_s);
  s += ", \"total_s\": " + number(r.build_s + r.pairs_s);
  s += ", \"pairs_per_s\": " + number(double(r.pairs) / r.pairs_s);
  if (r.copy_s > 0) {
    s += ", \"copy_s\": " + number(r.copy_s);
    s += ", \"build_over_copy\": " + number(r.build_s / r.copy_s);
    s += ", \"rebuild_over_copy\": " + number(r.rebuild_s / r.copy_s);
  }
  s += ", \"bytes_per_particle\": " + number(r.bytes_per_particle);
  if (r.one_thread_total_s > 0) {
    s += ", \"one_thread_total_s\": " + number(r.one_thread_total_s);
    s += ", \"thread_speedup\": " + number(r.one_thread_total_s / (r.build_s + r.pairs_s));
  }
  s += ", \"pairs_agree\": " + std::string(r.pairs_agree() ? "true" : "false");
  if (!r.broadphase.empty()) {
    s += ", \"broadphase\": \"" + r.broadphase + "\"";
    s += ", \"ratio\": " + number(r.ratio);
    s += ", \"candidates\": " + std::to_string(r.candidates);
    s += ", \"candidates_per_pair\": " + number(double(r.candidates) / double(std::max<std::uint64_t>(1, r.pairs)));
  }
  s += ", \"peers\": {";
  bool first = true;
  for (const auto& [name, t] : r.peers) {
    if (!first) s += ", ";
    first = false;
    s += "\"" + name + "\": {\"build_s\": " + number(t.build_s) +
         ", \"query_s\": " + number(t.query_s) + ", \"pairs\": " + std::to_string(t.pairs) +
         ", \"speedup\": " + number((t.build_s + t.query_s) / (r.build_s + r.pairs_s)) + "}";
  }
  s += "}}";
  return s;
}

std::string to_text(const GridBenchResult& r) {
  char line[256];
  std::string s;
  std::snprintf(line, sizeof line, "grid benchmark: %zu %s points, cutoff %.3g, %d thread(s), %zu cells\n",
                r.n, r.distribution.c_str(), r.cutoff, r.threads, r.cells);
  s += line;
  std::snprintf(line, sizeof line, "%-18s %12s %12s %12s %14s %9s\n", "method", "build [s]",
                "pairs [s]", "total [s]", "pairs", "vs grid");
  s += line;
  auto row = [&](const std::string& name, double b, double q, std::uint64_t p) {
    std::snprintf(line, sizeof line, "%-18s %12.5f %12.5f %12.5f %14llu %8.1fx\n", name.c_str(),
                  b, q, b + q, static_cast<unsigned long long>(p), (b + q) / (r.build_s + r.pairs_s));
    s += line;
  };
  row("cascade grid", r.build_s, r.pairs_s, r.pairs);
  for (const auto& [name, t] : r.peers) row(name, t.build_s, t.query_s, t.pairs);
  if (r.copy_s > 0) {
    std::snprintf(line, sizeof line,
                  "rebuild on sorted points %.5f s; copy of positions+velocities %.5f s "
                  "(build %.1fx, rebuild %.1fx of it)\n",
                  r.rebuild_s, r.copy_s, r.build_s / r.copy_s, r.rebuild_s / r.copy_s);
    s += line;
  }
  if (!r.broadphase.empty()) {
    std::snprintf(line, sizeof line, "%s broad phase, size ratio %.3g: %llu candidates, %.2f per pair\n",
                  r.broadphase.c_str(), r.ratio, static_cast<unsigned long long>(r.candidates),
                  double(r.candidates) / double(std::max<std::uint64_t>(1, r.pairs)));
    s += line;
  }
  if (r.one_thread_total_s > 0) {
    std::snprintf(line, sizeof line, "build + pairs on 1 thread %.5f s: %.2fx faster on %d threads\n",
                  r.one_thread_total_s, r.one_thread_total_s / (r.build_s + r.pairs_s), r.threads);
    s += line;
  }
  std::snprintf(line, sizeof line, "%.3g pairs/s, %.1f bytes per particle, pair counts %s\n",
                double(r.pairs) / r.pairs_s, r.bytes_per_particle,
                r.pairs_agree() ? "agree" : "DISAGREE");
  s += line;
  if (r.movers >= 0) {
    std::snprintf(line, sizeof line, "rebuild with %.4g of the points moved: repair %.5f s, full counting sort %.5f s (%.2fx)\n",
                  r.movers, r.repair_s, r.full_sort_s, r.full_sort_s / r.repair_s);
    s += line;
  }
  return s;
}

}  // namespace cascade::bench
