#include <gtest/gtest.h>

#include <atomic>
#include <vector>

#include "cascade/core/parallel.hpp"

namespace cascade {
namespace {

TEST(ChunkOf, CoversTheRangeExactlyOnceInOrder) {
  for (std::size_t n : {0u, 1u, 2u, 7u, 100u, 1001u}) {
    for (int workers : {1, 2, 3, 8, 13}) {
      std::size_t expected_begin = 0;
      for (int w = 0; w < workers; ++w) {
        const IndexRange r = chunk_of(n, workers, w);
        EXPECT_EQ(r.begin, expected_begin);
        EXPECT_LE(r.begin, r.end);
        // Balanced: sizes differ by at most one.
        EXPECT_LE(r.size(), n / workers + 1);
        EXPECT_GE(r.size(), n / workers);
        expected_begin = r.end;
      }
      EXPECT_EQ(expected_begin, n);
    }
  }
}

TEST(RunWorkers, EveryWorkerRunsExactlyOnce) {
  for (int workers : {1, 2, 5, 64}) {
    std::vector<std::atomic<int>> runs(static_cast<std::size_t>(workers));
    run_workers(workers, [&](int w) { ++runs[static_cast<std::size_t>(w)]; });
    for (auto& r : runs) EXPECT_EQ(r.load(), 1);
  }
}

TEST(ParallelFor, VisitsEveryIndexOnce) {
  set_thread_count(3);
  std::vector<int> seen(1000, 0);
  parallel_for(seen.size(), [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) ++seen[i];
  });
  for (int s : seen) EXPECT_EQ(s, 1);
  set_thread_count(0);
  EXPECT_EQ(thread_count(), 1) << "a thread count below 1 is clamped to 1";
}

}  // namespace
}  // namespace cascade
