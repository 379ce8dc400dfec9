#pragma once
/// \file Benchmark and test triangle pairs by kind, each with a known character: random
/// (a mix of far, near and intersecting), near-parallel, touching at a known distance,
/// intersecting (one edge pierces the other's interior), degenerate (needles, zero area).

#include <cstdint>
#include <string_view>
#include <vector>

#include "cascade/narrowphase/triangle_distance.hpp"

namespace cascade::bench {

enum class PairKind : std::uint8_t { kRandom, kNearParallel, kTouching, kIntersecting, kDegenerate, kParticles };

/// Triangle pairs (a[i], b[i]) of one kind at length scale `scale`; for kTouching,
/// `known_distance[i]` is the analytic distance (else empty). kParticles is the seed's
/// workload: every triangle pair of two granulates of 40 triangles and radius `scale` whose
/// bounding spheres overlap by 0-10 % (a new random pose per particle pair), 1,600 pairs each.
struct TrianglePairs {
  narrowphase::TriangleSoA a, b;
  std::vector<double> known_distance;
  [[nodiscard]] std::size_t size() const { return a.size(); }
};

[[nodiscard]] TrianglePairs make_triangle_pairs(PairKind kind, std::size_t n, double scale,
                                                std::uint64_t seed);

}  // namespace cascade::bench
