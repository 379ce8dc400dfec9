// Rebuilding the grid and enumerating pairs allocate nothing once the buffers have grown:
// global operator new is replaced to count allocations while a flag is set.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "cascade/core/parallel.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "point_sets.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void* counted_alloc(std::size_t size, std::size_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  void* p = align > alignof(std::max_align_t)
                ? std::aligned_alloc(align, (size + align - 1) / align * align)
                : std::malloc(size == 0 ? 1 : size);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t size) { return counted_alloc(size, 0); }
void* operator new[](std::size_t size) { return counted_alloc(size, 0); }
void* operator new(std::size_t size, std::align_val_t a) { return counted_alloc(size, std::size_t(a)); }
void* operator new[](std::size_t size, std::align_val_t a) { return counted_alloc(size, std::size_t(a)); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace cascade {
namespace {

TEST(GridAllocation, RebuildAndEnumerationAllocateNothingAfterWarmUp) {
  set_thread_count(2);
  auto p = bench::uniform_points(20000, 1.0, bench::kBenchDensity, 5);
  GridSpec spec;
  spec.cell_size = 1.0;
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec);  // warm-up: buffers reach capacity
  std::uint64_t pairs[2] = {0, 0};
  grid.for_each_pair_parallel(1.0, [&](int w, const PairGeometry&) { ++pairs[w]; });

  g_allocations = 0;
  g_counting = true;
  for (int step = 0; step < 5; ++step) {
    // Particles move a little, as between time steps.
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += 1e-3 * double(step % 3) - 1e-3;
    grid.build(p.x, p.y, p.z, spec);
    grid.for_each_pair_parallel(1.0, [&](int w, const PairGeometry&) { ++pairs[w]; });
    grid.for_each_neighbor(1.0, [&](int w, const PairGeometry&) { ++pairs[w]; });
    grid.for_each_pair(1.0, [&](const PairGeometry&) { ++pairs[0]; });
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(pairs[0] + pairs[1], 0u);
}

}  // namespace
}  // namespace cascade
