#pragma once
/// \file A small, fast, seedable random generator whose streams are identical on every platform
/// and standard library (std::uniform_real_distribution is not), so that generated scenes and
/// test data are reproducible bit for bit.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace cascade {

/// SplitMix64 (Steele, Lea & Flood 2014): passes BigCrush, one 64-bit state word.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  /// The generator's whole state: Random(r.state()) continues r's stream (checkpoints).
  [[nodiscard]] std::uint64_t state() const { return state_; }

  /// Next 64 random bits.
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box–Muller; the second value is discarded to keep the stream simple).
  double normal() {
    const double u = 1.0 - uniform();  // (0, 1]: log is finite
    const double v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
  }

 private:
  std::uint64_t state_;
};

}  // namespace cascade
