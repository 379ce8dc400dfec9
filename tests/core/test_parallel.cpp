#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/balanced_chunks.hpp"
#include "cascade/core/meeting_tiles.hpp"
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

TEST(AlignedVector, LargeArraysStartOnAHugePageAndSmallOnesOnACacheLine) {
  // The huge-page hint needs whole 2 MiB pages from the array's start: arrays of 4 MiB and more
  // are aligned to one (and freed with the same alignment: ASan checks the pairing).
  AlignedVector<double> small(1000), large(kHugeArrayBytes / sizeof(double));
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(small.data()) % kCacheLine, 0u);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(large.data()) % kHugePageBytes, 0u);
  large.assign(large.size(), 1.5);  // every page writable
  EXPECT_EQ(large.back(), 1.5);
  large.resize(2 * large.size(), 2.5);  // regrowth: a new huge block, the old one freed
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(large.data()) % kHugePageBytes, 0u);
  EXPECT_EQ(large.front(), 1.5);
  EXPECT_EQ(large.back(), 2.5);
}

TEST(MeetingTiles, WorkersTakeEveryIndexOnceFromBothEndsOfTheirSegment) {
  // Real threads racing for the tiles (the ThreadSanitizer build runs this too): every index
  // of the range is taken exactly once, each by a worker of the segment it lies in, the front
  // worker's tiles ascending from the segment's start and the back worker's descending from its
  // end.
  for (int workers : {1, 2, 3, 4, 5}) {
    for (std::size_t n : {0u, 1u, 37u, 1000u, 100003u}) {
      const std::size_t tile = 16;
      BalancedChunks chunks;
      chunks.prepare(n, tile_segments(workers));
      MeetingTiles tiles;
      for (int round = 0; round < 3; ++round) {
        tiles.start(workers, chunks);
        std::vector<std::atomic<int>> taken_by(n);
        for (auto& t : taken_by) t = -1;
        std::vector<std::vector<IndexRange>> got(static_cast<std::size_t>(workers));
#pragma omp parallel for num_threads(workers) schedule(static, 1)
        for (int w = 0; w < workers; ++w) {
          for (IndexRange r; tiles.take(w, tile, r);) {
            got[static_cast<std::size_t>(w)].push_back(r);
            for (std::size_t i = r.begin; i < r.end; ++i) {
              int none = -1;
              taken_by[i].compare_exchange_strong(none, w);
            }
          }
          tiles.finished(w, 1.0 + w);
        }
        for (std::size_t i = 0; i < n; ++i) {
          const int w = taken_by[i];
          ASSERT_GE(w, 0) << "index " << i << " never taken (" << workers << " workers, n " << n << ")";
          const IndexRange seg = chunks.chunk(tile_seat(w).segment);
          EXPECT_TRUE(i >= seg.begin && i < seg.end) << i;
        }
        std::size_t total = 0;
        for (int w = 0; w < workers; ++w) {
          const auto& rs = got[static_cast<std::size_t>(w)];
          const IndexRange seg = chunks.chunk(tile_seat(w).segment);
          for (std::size_t k = 0; k < rs.size(); ++k) {
            total += rs[k].size();
            EXPECT_GT(rs[k].size(), 0u);
            const bool front = tile_seat(w).front;
            if (k == 0) EXPECT_EQ(front ? rs[k].begin : rs[k].end, front ? seg.begin : seg.end);
            else EXPECT_EQ(front ? rs[k].begin : rs[k].end, front ? rs[k - 1].end : rs[k - 1].begin);
          }
        }
        EXPECT_EQ(total, n) << "an index taken twice";
        tiles.record(chunks);  // a pair's time is its slower worker's
        chunks.rebalance();
      }
    }
  }
}

}  // namespace
}  // namespace cascade
