#pragma once
/// \file The flop model of the narrow phase, counted rather than estimated: the kernels are
/// instantiated with a number type that counts each arithmetic operation it performs. The
/// kernels are branch-free, so every pair costs the same count, whatever its geometry.
/// Counted as one flop each, as hardware FP counters do: + − × ÷ √ min max (a negation is a
/// subtraction from zero in the SIMD code); a fused multiply-add as two. Not counted: comparisons and selects (blends).

#include <cstdint>

#include "cascade/core/simd.hpp"

namespace cascade::bench {

struct Counted {
  double v = 0;
  static inline thread_local std::uint64_t flops = 0;
  Counted() = default;
  Counted(double x) : v(x) {}  // NOLINT: the kernels write V(1.0)
  friend Counted operator+(Counted a, Counted b) { return ++flops, Counted(a.v + b.v); }
  friend Counted operator-(Counted a, Counted b) { return ++flops, Counted(a.v - b.v); }
  friend Counted operator*(Counted a, Counted b) { return ++flops, Counted(a.v * b.v); }
  friend Counted operator/(Counted a, Counted b) { return ++flops, Counted(a.v / b.v); }
  friend Counted operator-(Counted a) { return ++flops, Counted(-a.v); }
  friend bool operator<(Counted a, Counted b) { return a.v < b.v; }
  friend bool operator<=(Counted a, Counted b) { return a.v <= b.v; }
  friend bool operator>(Counted a, Counted b) { return a.v > b.v; }
  friend bool operator>=(Counted a, Counted b) { return a.v >= b.v; }
  friend bool operator==(Counted a, Counted b) { return a.v == b.v; }
  friend bool operator!=(Counted a, Counted b) { return a.v != b.v; }
  friend Counted select(bool m, Counted a, Counted b) { return m ? a : b; }
  friend Counted vmin(Counted a, Counted b) { return ++flops, (a.v < b.v ? a : b); }
  friend Counted vmax(Counted a, Counted b) { return ++flops, (a.v > b.v ? a : b); }
  friend Counted vsqrt(Counted a) { return ++flops, Counted(simd::vsqrt(a.v)); }
  friend Counted fmadd(Counted a, Counted b, Counted c) { return flops += 2, Counted(simd::fmadd(a.v, b.v, c.v)); }
  friend Counted fmsub(Counted a, Counted b, Counted c) { return flops += 2, Counted(simd::fmsub(a.v, b.v, c.v)); }
};

/// Flops per pair of the exact and the penalty kernel (with the given parameters), and of
/// the final square root every batch driver takes.
struct FlopModel {
  std::uint64_t exact = 0;
  std::uint64_t penalty = 0;
};
[[nodiscard]] FlopModel count_flops(int penalty_iterations);

}  // namespace cascade::bench
