#pragma once
/// \file Tiles of index ranges that workers take from both ends of a segment until they meet:
/// for loops whose result per index does not depend on which worker computes it (the DEM's kick
/// and force passes). Two workers share each segment, one from its front and one from its back,
/// so the split between them follows this round's actual speeds. A partition by the previous
/// round's times (BalancedChunks) left both DEM passes waiting at their barriers for the other
/// worker, ~5 % of a step on a shared 2-core machine, because one round's noise is not the next
/// one's (docs/benchmarks.md). The segments themselves, one per pair of workers, can still follow
/// measured times (BalancedChunks over the pairs).

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "cascade/core/balanced_chunks.hpp"
#include "cascade/core/parallel.hpp"

namespace cascade {

/// Where worker w works: segment w / 2, from its front (even w) or its back (odd w). An odd
/// last worker has its segment alone.
struct TileSeat {
  int segment;
  bool front;
};
[[nodiscard]] inline int tile_segments(int workers) { return (std::max(workers, 1) + 1) / 2; }
[[nodiscard]] inline TileSeat tile_seat(int worker) { return {worker / 2, worker % 2 == 0}; }

/// One segment's untaken part [lo, hi), both ends in one atomic word (offsets from the
/// segment's start: a segment is below 2^32 indices, like every slot index here).
class MeetingSegment {
 public:
  void reset(IndexRange r) {
    base_ = r.begin;
    ends_.store(std::uint64_t{r.end - r.begin} << 32, std::memory_order_relaxed);
  }
  /// The next tile from one end: a quarter of what is left (guided: a few dozen atomic
  /// operations a round, and the last tiles small), rounded to whole `tile`s, at least one
  /// `tile`, or what is left; false once the two ends have met.
  [[nodiscard]] bool take(bool front, std::size_t tile, IndexRange& out) {
    std::uint64_t v = ends_.load(std::memory_order_relaxed);
    for (;;) {
      const std::size_t lo = v & 0xffffffffu, hi = v >> 32;
      if (lo >= hi) return false;
      const std::size_t left = hi - lo;
      const std::size_t size = std::min(left, std::max(tile, left / 4 / tile * tile));
      const std::uint64_t next = front ? v + size : v - (std::uint64_t{size} << 32);
      if (ends_.compare_exchange_weak(v, next, std::memory_order_relaxed)) {
        out = front ? IndexRange{base_ + lo, base_ + lo + size} : IndexRange{base_ + hi - size, base_ + hi};
        return true;
      }
    }
  }

 private:
  alignas(64) std::atomic<std::uint64_t> ends_{0};  // lo | hi << 32; its own cache line
  std::size_t base_ = 0;
};

/// The segments of one parallel round: set up by the calling thread before the workers start
/// (start()), then taken from by the workers (take()).
class MeetingTiles {
 public:
  MeetingTiles() = default;
  // A round lives between start() and record(): a copy (of an engine) starts with none.
  MeetingTiles(const MeetingTiles&) {}
  MeetingTiles& operator=(const MeetingTiles&) { return *this; }
  /// A round over the chunks of `chunks`, prepared for tile_segments(workers) chunks: chunk s
  /// is segment s.
  void start(int workers, const BalancedChunks& chunks) {
    const int segments = tile_segments(workers);
    if (segments != count_) segments_ = std::make_unique<MeetingSegment[]>(static_cast<std::size_t>(segments)), count_ = segments;
    for (int s = 0; s < segments; ++s) segments_[static_cast<std::size_t>(s)].reset(chunks.chunk(s));
    seconds_.assign(static_cast<std::size_t>(workers), 0.0);
  }
  /// Worker w's next tile (see MeetingSegment::take); false when its segment is done.
  [[nodiscard]] bool take(int worker, std::size_t tile, IndexRange& out) {
    const TileSeat seat = tile_seat(worker);
    return segments_[static_cast<std::size_t>(seat.segment)].take(seat.front, tile, out);
  }
  /// Worker w's time in this round (each worker writes only its own).
  void finished(int worker, double seconds) { seconds_[static_cast<std::size_t>(worker)] = seconds; }
  /// After the round: each segment's time (its slower worker's) into `chunks`, for its next
  /// boundaries between the segments.
  void record(BalancedChunks& chunks) const {
    for (std::size_t w = 0; w < seconds_.size(); w += 2)
      chunks.record(static_cast<int>(w / 2), w + 1 < seconds_.size() ? std::max(seconds_[w], seconds_[w + 1]) : seconds_[w]);
  }

 private:
  std::unique_ptr<MeetingSegment[]> segments_;
  int count_ = 0;
  std::vector<double> seconds_;  // per worker
};

}  // namespace cascade
