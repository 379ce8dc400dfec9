// Validation: the exact distance against FCL's TriangleDistance::triDistance (PQP's TriDist)
// on a million random pairs. Where the two differ by more than rounding, ours must be the
// smaller (our closest points lie on the triangles, so our distance is achievable) and pass
// the optimality certificate: then FCL is the one that is wrong.
#include <gtest/gtest.h>

#include <fcl/narrowphase/detail/primitive_shape_algorithm/triangle_distance.h>

#include <cstdio>

#include "cascade/narrowphase/triangle_distance.hpp"
#include "narrowphase/certificate.hpp"
#include "triangle_pairs.hpp"

namespace cascade::narrowphase {
namespace {

TEST(ExactAgainstFcl, AMillionRandomPairs) {
  constexpr std::size_t kPairs = 1'000'000;
  std::size_t disagreements = 0;
  for (bench::PairKind kind : {bench::PairKind::kRandom, bench::PairKind::kNearParallel}) {
    const std::size_t n = kind == bench::PairKind::kRandom ? kPairs : kPairs / 10;
    const auto pairs = bench::make_triangle_pairs(kind, n, 1.0, 2024);
    DistanceSoA ours;
    pair_distances(pairs.a, pairs.b, ours, {Method::kExact, true, {}});
    for (std::size_t i = 0; i < n; ++i) {
      const Triangle a = pairs.a.get(i), b = pairs.b.get(i);
      fcl::Vector3d P[3], Q[3], p, q;
      for (int k = 0; k < 3; ++k) {
        P[k] = {a.v[k][0], a.v[k][1], a.v[k][2]};
        Q[k] = {b.v[k][0], b.v[k][1], b.v[k][2]};
      }
      const double d_fcl = fcl::detail::TriangleDistance<double>::triDistance(P, Q, p, q);
      const double d = ours.distance[i];
      if (std::abs(d - d_fcl) <= 1e-12) continue;
      ++disagreements;
      ASSERT_LT(d, d_fcl) << "pair " << i << ": FCL found a closer pair of points than ours";
      ASSERT_TRUE(test::certified(a, b, ours.get(i), 1e-12)) << "pair " << i;
    }
  }
  std::printf("exact vs FCL: %zu disagreements beyond 1e-12, in each ours is smaller and certified\n",
              disagreements);
}

}  // namespace
}  // namespace cascade::narrowphase
