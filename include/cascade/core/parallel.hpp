#pragma once
/// \file The one way Cascade runs loops on several threads: a fixed partition of an index range
/// into contiguous chunks, one per worker. The partition depends only on the range and the worker
/// count, so results that are combined in worker order do not depend on thread scheduling.

#include <algorithm>
#include <cstddef>

#include <omp.h>

namespace cascade {

/// Worker threads used by parallel_for (OpenMP's default unless set_thread_count was called).
int thread_count();

/// Sets the worker count for all later parallel loops; n < 1 is clamped to 1.
void set_thread_count(int n);

/// A half-open index range [begin, end).
struct IndexRange {
  std::size_t begin = 0;
  std::size_t end = 0;
  [[nodiscard]] std::size_t size() const { return end - begin; }
};

/// The chunk of [0, n) that worker `w` of `workers` owns: contiguous, in worker order.
[[nodiscard]] inline IndexRange chunk_of(std::size_t n, int workers, int w) {
  const auto t = static_cast<std::size_t>(workers);
  const auto i = static_cast<std::size_t>(w);
  return {n / t * i + std::min(i, n % t), n / t * (i + 1) + std::min(i + 1, n % t)};
}

/// Calls fn(worker) on each of `workers` threads concurrently (worker = 0 .. workers-1).
template <class F>
void run_workers(int workers, F&& fn) {
  if (workers <= 1) {
    fn(0);
    return;
  }
#pragma omp parallel num_threads(workers)
  {
    // OpenMP may grant fewer threads than asked for; every worker id still runs exactly once.
    const int team = omp_get_num_threads();
    for (int w = omp_get_thread_num(); w < workers; w += team) fn(w);
  }
}

/// Workers for a loop of n iterations: thread_count(), but no more than one per `grain`
/// iterations (small loops run on fewer workers: a thread team costs microseconds).
[[nodiscard]] inline int workers_for(std::size_t n, std::size_t grain = 512) {
  const std::size_t useful = grain > 0 ? (n + grain - 1) / grain : n;
  return static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(useful, static_cast<std::size_t>(thread_count()))));
}

/// Calls fn(begin, end, worker) once per worker on contiguous chunks of [0, n); chunks are at
/// least `grain` long.
template <class F>
void parallel_for(std::size_t n, F&& fn, std::size_t grain = 512) {
  const int workers = workers_for(n, grain);
  run_workers(workers, [&](int w) {
    const IndexRange r = chunk_of(n, workers, w);
    fn(r.begin, r.end, w);
  });
}

/// A worker's own T (a vector it appends to, a counter) alone on its cache lines: used as the
/// element of a per-worker array. Plain neighbouring elements share a line, and workers writing
/// them (a vector's end pointer at every push) stall each other — collecting grid pairs into
/// per-worker vectors ran 2.3 times slower on 2 threads that way (measured).
template <class T>
struct alignas(64) PerWorker : T {
  using T::T;
};

}  // namespace cascade
