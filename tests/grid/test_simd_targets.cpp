// The grid's pair kernel on every SIMD target this CPU runs (core/simd_targets.hpp): the same
// pairs, in the same order, with the same separations to the bit as the scalar kernel — open
// and periodic boxes, half and full stencils, batches and point queries — and the target
// selection itself (CASCADE_SIMD's names, a target the CPU lacks refused).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/core/simd_targets.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {
namespace {

using simd::Target;

// Everything a traversal reports, as bits: slots and separations.
struct Trace {
  std::vector<std::uint32_t> slots;
  std::vector<std::uint64_t> bits;
  void add(std::uint32_t i, std::uint32_t j, double dx, double dy, double dz, double r2) {
    slots.push_back(i);
    slots.push_back(j);
    for (double v : {dx, dy, dz, r2}) {
      std::uint64_t b;
      std::memcpy(&b, &v, 8);
      bits.push_back(b);
    }
  }
  bool operator==(const Trace&) const = default;
};

// Random points in a box with a few exact duplicates and points on cell borders.
Trace traverse(bool periodic) {
  Random rng(periodic ? 11 : 5);
  const std::size_t n = 20'000;
  std::vector<double> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = rng.uniform(), y[i] = rng.uniform(), z[i] = rng.uniform();
  for (std::size_t i = 0; i < 50; ++i) x[n - 1 - i] = x[i], y[n - 1 - i] = y[i], z[n - 1 - i] = z[i];
  for (std::size_t i = 50; i < 100; ++i) x[i] = 0.05 * double(i % 20);
  const double cutoff = 0.05;
  GridSpec spec;
  spec.cell_size = cutoff;
  spec.domain = Box{{0, 0, 0}, {1, 1, 1}};
  if (periodic) spec.periodic = {true, true, true};
  UniformGrid g;
  g.build(x, y, z, spec);
  Trace t;  // one worker: the batches arrive in one order, into one trace
  const int threads = thread_count();
  set_thread_count(1);
  g.for_each_pair(cutoff, [&](const PairGeometry& p) { t.add(p.i, p.j, p.dx, p.dy, p.dz, p.r2); });
  g.for_each_neighbor_batch(cutoff, [&](int, const NeighborBatch& b) {
    for (std::uint32_t k = 0; k < b.count; ++k) t.add(b.i, b.j[k], b.dx[k], b.dy[k], b.dz[k], b.r2[k]);
  });
  for (std::size_t q = 0; q < 200; ++q)
    g.for_each_in_box(x[q] + 0.01, y[q], z[q] - 0.01, 2 * cutoff,
                      [&](const PairGeometry& p) { t.add(p.i, p.j, p.dx, p.dy, p.dz, p.r2); });
  set_thread_count(threads);
  return t;
}

TEST(SimdTargets, EveryTargetFindsTheScalarKernelsPairsToTheBit) {
  const std::vector<Target> targets = simd::supported_targets();
  ASSERT_FALSE(targets.empty());
  const Target before = simd::active_target();
  simd::set_active_target(targets.front());
  const Trace open = traverse(false), wrapped = traverse(true);
  EXPECT_GT(open.slots.size(), 100'000u);
  for (Target t : targets) {
    simd::set_active_target(t);
    EXPECT_TRUE(traverse(false) == open) << simd::target_name(t) << ", open box";
    EXPECT_TRUE(traverse(true) == wrapped) << simd::target_name(t) << ", periodic box";
  }
  simd::set_active_target(before);
  if (simd::kDispatch) {  // a dispatching build holds all three; this CPU runs at least AVX2 in CI
    EXPECT_EQ(targets.front(), Target::scalar);
  }
}

TEST(SimdTargets, NamesAndRefusals) {
  for (Target t : {Target::scalar, Target::avx2, Target::avx512})
    EXPECT_EQ(simd::parse_target(simd::target_name(t)), t);
  EXPECT_FALSE(simd::parse_target("sse4"));
  const std::vector<Target> targets = simd::supported_targets();
  for (Target t : {Target::scalar, Target::avx2, Target::avx512}) {
    const bool runs = std::find(targets.begin(), targets.end(), t) != targets.end();
    if (!runs) {
      EXPECT_THROW(simd::set_active_target(t), Error) << simd::target_name(t);
    }
  }
}

}  // namespace
}  // namespace cascade
