// Google Benchmark micro benchmarks of the uniform grid's stages.
#include <benchmark/benchmark.h>

#include "cascade/grid/uniform_grid.hpp"
#include "point_sets.hpp"

namespace {

using cascade::bench::kBenchDensity;
using cascade::bench::uniform_points;

// The benchmark's points (1.43 per cutoff³, cutoff 1) and a grid built on them.
struct Setup {
  cascade::bench::PointCloud points;
  cascade::GridSpec spec;
  cascade::UniformGrid grid;
  explicit Setup(benchmark::State& state)
      : points(uniform_points(static_cast<std::size_t>(state.range(0)), 1.0, kBenchDensity, 1)) {
    spec.cell_size = 1.0;
    grid.build(points.x, points.y, points.z, spec);
  }
};

void BM_GridBuild(benchmark::State& state) {
  const auto p = uniform_points(static_cast<std::size_t>(state.range(0)), 1.0, kBenchDensity, 1);
  cascade::GridSpec spec;
  spec.cell_size = 1.0;
  cascade::UniformGrid grid;
  for (auto _ : state) grid.build(p.x, p.y, p.z, spec);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_GridBuild)->RangeMultiplier(10)->Range(10'000, 1'000'000)->Unit(benchmark::kMillisecond);

void BM_GridRebuildSorted(benchmark::State& state) {
  const auto p = uniform_points(static_cast<std::size_t>(state.range(0)), 1.0, kBenchDensity, 1);
  cascade::GridSpec spec;
  spec.cell_size = 1.0;
  cascade::UniformGrid first, grid;
  first.build(p.x, p.y, p.z, spec);
  const std::size_t n = p.size();
  std::vector<double> x(first.sorted_x(), first.sorted_x() + n), y(first.sorted_y(), first.sorted_y() + n),
      z(first.sorted_z(), first.sorted_z() + n);
  for (auto _ : state) grid.build(x, y, z, spec);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_GridRebuildSorted)->RangeMultiplier(10)->Range(10'000, 1'000'000)->Unit(benchmark::kMillisecond);

void BM_GridPairs(benchmark::State& state) {
  Setup setup(state);
  for (auto _ : state) {
    std::uint64_t pairs = 0;
    setup.grid.for_each_pair(1.0, [&](const cascade::PairGeometry&) { ++pairs; });
    benchmark::DoNotOptimize(pairs);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_GridPairs)->RangeMultiplier(10)->Range(10'000, 1'000'000)->Unit(benchmark::kMillisecond);

void BM_GridPairsParallel(benchmark::State& state) {
  Setup setup(state);
  struct alignas(64) Tally {
    std::uint64_t pairs = 0;
  };
  std::vector<Tally> tally(static_cast<std::size_t>(cascade::thread_count()));
  for (auto _ : state) {
    setup.grid.for_each_pair_parallel(1.0, [&](int w, const cascade::PairGeometry&) { ++tally[static_cast<std::size_t>(w)].pairs; });
    benchmark::DoNotOptimize(tally.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_GridPairsParallel)->RangeMultiplier(10)->Range(10'000, 1'000'000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
