#include <gtest/gtest.h>

#include <atomic>
#include <vector>

#include "cascade/core/balanced_chunks.hpp"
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

namespace cascade {
namespace {

// The time each chunk would take if index i cost cost(i).
template <class Cost>
void time_round(BalancedChunks& c, int workers, Cost cost) {
  for (int w = 0; w < workers; ++w) {
    const IndexRange r = c.chunk(w);
    double t = 0;
    for (std::size_t i = r.begin; i < r.end; ++i) t += cost(i);
    c.record(w, t);
  }
  c.rebalance();
}

TEST(BalancedChunks, ConvergeToEqualTimesAndAlwaysCoverTheRange) {
  const std::size_t n = 100000;
  // Contacts only in the lower third: four times the cost there.
  auto cost = [](std::size_t i) { return i < 33333 ? 4.0 : 1.0; };
  for (int workers : {2, 3, 7}) {
    BalancedChunks c;
    c.prepare(n, workers);
    EXPECT_EQ(c.chunk(0).begin, 0u);
    EXPECT_EQ(c.chunk(workers - 1).end, n);
    for (int round = 0; round < 30; ++round) {
      c.prepare(n, workers);
      time_round(c, workers, cost);
      std::size_t next = 0;
      for (int w = 0; w < workers; ++w) {
        ASSERT_EQ(c.chunk(w).begin, next) << "round " << round;
        ASSERT_GT(c.chunk(w).size(), 0u);
        next = c.chunk(w).end;
      }
      ASSERT_EQ(next, n);
    }
    double most = 0, total = 0;
    for (int w = 0; w < workers; ++w) {
      double t = 0;
      for (std::size_t i = c.chunk(w).begin; i < c.chunk(w).end; ++i) t += cost(i);
      most = std::max(most, t);
      total += t;
    }
    EXPECT_LT(most / (total / workers), 1.01) << workers << " workers";
  }
}

TEST(BalancedChunks, ScaleWithTheRangeAndResetForANewWorkerCount) {
  BalancedChunks c;
  c.prepare(1000, 2);
  for (int round = 0; round < 100; ++round) time_round(c, 2, [](std::size_t i) { return i < 100 ? 9.0 : 1.0; });
  const std::size_t split = c.chunk(0).end;  // the first 100 cost 900, the other 900 as much
  EXPECT_NEAR(double(split), 100.0, 2.0);
  c.prepare(2000, 2);
  EXPECT_EQ(c.chunk(0).end, 2 * split);
  EXPECT_EQ(c.chunk(1).end, 2000u);
  c.prepare(2000, 4);
  for (int w = 0; w < 4; ++w) EXPECT_EQ(c.chunk(w).size(), 500u);
  // A glitch (a negative or NaN time) leaves the boundaries alone.
  c.record(0, -1.0), c.record(1, 1.0), c.record(2, 1.0), c.record(3, 1.0);
  c.rebalance();
  for (int w = 0; w < 4; ++w) EXPECT_EQ(c.chunk(w).size(), 500u);
}

}  // namespace
}  // namespace cascade
