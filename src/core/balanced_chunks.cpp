#include "cascade/core/balanced_chunks.hpp"

#include <algorithm>
#include <cmath>

namespace cascade {

void BalancedChunks::prepare(std::size_t n, int workers) {
  workers = std::max(workers, 1);
  const auto w = static_cast<std::size_t>(workers);
  if (workers != workers_) {
    workers_ = workers;
    bounds_.resize(w + 1);
    seconds_.assign(w, 0.0);
    target_.resize(w + 1);
    for (std::size_t i = 0; i < w; ++i) bounds_[i] = chunk_of(n, workers, static_cast<int>(i)).begin;
    bounds_[w] = n;
  } else if (n != n_) {
    // Scaled (particles migrated between processes): the boundaries stay where the cost was.
    for (std::size_t i = 1; i < w; ++i)
      bounds_[i] = std::min(n, static_cast<std::size_t>(double(bounds_[i]) * double(n) / double(std::max<std::size_t>(n_, 1))));
    bounds_[w] = n;
  }
  n_ = n;
}

void BalancedChunks::rebalance() {
  const auto w = static_cast<std::size_t>(workers_);
  if (w < 2 || n_ < 2 * w) return;
  double total = 0.0;
  for (std::size_t i = 0; i < w; ++i) {
    // An empty chunk has no density to measure; a non-finite time (a clock glitch) is ignored.
    if (!(seconds_[i] >= 0.0) || !std::isfinite(seconds_[i])) return;
    total += seconds_[i];
  }
  if (!(total > 0.0)) return;
  // The cumulative cost is piecewise linear in the index: walk it to each multiple of
  // total / w.
  target_[0] = 0, target_[w] = n_;
  std::size_t chunk = 0;
  double before = 0.0;  // cost of the chunks below `chunk`
  for (std::size_t k = 1; k < w; ++k) {
    const double goal = total * double(k) / double(w);
    while (chunk + 1 < w && before + seconds_[chunk] < goal) before += seconds_[chunk++];
    const double size = double(bounds_[chunk + 1] - bounds_[chunk]);
    const double frac = seconds_[chunk] > 0.0 ? std::clamp((goal - before) / seconds_[chunk], 0.0, 1.0) : 0.5;
    target_[k] = bounds_[chunk] + static_cast<std::size_t>(frac * size);
  }
  // Half way there: one noisy round (the machine is shared) moves the boundaries only so far.
  // Every chunk keeps at least one index, so every chunk keeps being measured.
  for (std::size_t k = 1; k < w; ++k) {
    const double moved = 0.5 * (double(target_[k]) + double(bounds_[k]));
    const std::size_t lo = bounds_[k - 1] + 1, hi = n_ - (w - k);
    bounds_[k] = std::clamp(static_cast<std::size_t>(moved), lo, std::max(lo, hi));
  }
}

}  // namespace cascade
