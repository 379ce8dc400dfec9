// Triangle distance: every method against the certificate (an independent proof of the
// distance), analytic cases, the SIMD twin against the scalar code, and the hybrids' promise
// that they miss no contact the exact method finds.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/simd_targets.hpp"
#include "cascade/narrowphase/triangle_distance.hpp"
#include "narrowphase/certificate.hpp"
#include "triangle_pairs.hpp"

namespace cascade::narrowphase {
namespace {

using bench::PairKind;

constexpr PairKind kKinds[] = {PairKind::kRandom, PairKind::kNearParallel, PairKind::kTouching,
                               PairKind::kIntersecting, PairKind::kDegenerate};
constexpr double kScales[] = {1e-6, 1e-3, 1.0, 1e3};
const char* name(PairKind k) {
  const char* names[] = {"random", "near-parallel", "touching", "intersecting", "degenerate"};
  return names[static_cast<int>(k)];
}

Triangle tri(double ax, double ay, double az, double bx, double by, double bz, double cx,
             double cy, double cz) {
  return Triangle{{{ax, ay, az}, {bx, by, bz}, {cx, cy, cz}}};
}

TEST(ExactDistance, ParallelOffsetTrianglesAreTheirOffsetApart) {
  const Triangle a = tri(0, 0, 0, 1, 0, 0, 0, 1, 0);
  const Triangle b = tri(0.1, 0.1, 0.25, 0.9, 0.05, 0.25, 0.2, 0.6, 0.25);
  const TriangleDistance r = exact_distance(a, b);
  EXPECT_DOUBLE_EQ(r.distance, 0.25);
  EXPECT_FALSE(r.touching);
  EXPECT_TRUE(test::certified(a, b, r, 1e-14));
}

TEST(ExactDistance, CrossedEdgesMeetAtTheirClosestPoints) {
  const Triangle a = tri(0, 0, 0, 1, 0, 0, 0.5, -1, -1);   // edge along x at z = 0
  const Triangle b = tri(0.5, -0.5, 0.3, 0.5, 0.5, 0.3, 0.5, 0, 2);  // edge along y at z = 0.3
  const TriangleDistance r = exact_distance(a, b);
  EXPECT_NEAR(r.distance, 0.3, 1e-15);
  EXPECT_NEAR(r.p[0], 0.5, 1e-15);
  EXPECT_NEAR(r.q[2], 0.3, 1e-15);
}

TEST(ExactDistance, APiercingTriangleIsAtDistanceZeroAndFlagged) {
  // b pierces a's interior: no edge of a comes near b, no vertex of either projects onto the
  // other at distance 0 — the case edge and vertex tests alone get wrong.
  const Triangle a = tri(-1, -1, 0, 2, -1, 0, -1, 2, 0);
  const Triangle b = tri(0.2, 0.2, -0.5, 0.2, 0.2, 0.5, 0.4, 0.1, 0.6);
  const TriangleDistance r = exact_distance(a, b);
  EXPECT_EQ(r.distance, 0.0);
  EXPECT_TRUE(r.touching);
  EXPECT_NEAR(r.p[0], 0.2, 1e-15);
  EXPECT_NEAR(r.p[2], 0.0, 1e-15);
}

TEST(ExactDistance, CoplanarOverlapAndContainmentAreTouching) {
  const Triangle a = tri(0, 0, 0, 4, 0, 0, 0, 4, 0);
  EXPECT_EQ(exact_distance(a, tri(1, 1, 0, 2, 1, 0, 1, 2, 0)).distance, 0.0);   // inside
  EXPECT_EQ(exact_distance(a, tri(3, -1, 0, 3, 3, 0, 5, 1, 0)).distance, 0.0);  // edges cross
  // Coplanar and disjoint: vertex (4, 0) of a to vertex (5, 0) of b.
  EXPECT_NEAR(exact_distance(a, tri(5, 0, 0, 6, 0, 0, 5, 1, 0)).distance, 1.0, 1e-15);
}

TEST(ExactDistance, DegenerateTrianglesAreSegmentsAndPoints) {
  const Triangle a = tri(0, 0, 0, 1, 0, 0, 0, 1, 0);
  const Triangle point = tri(0.2, 0.2, 0.5, 0.2, 0.2, 0.5, 0.2, 0.2, 0.5);
  EXPECT_NEAR(exact_distance(a, point).distance, 0.5, 1e-15);
  const Triangle segment = tri(-1, 0.3, -1, 1, 0.3, 1, 0, 0.3, 0);  // collinear, pierces a
  EXPECT_EQ(exact_distance(a, segment).distance, 0.0);
  EXPECT_EQ(exact_distance(point, point).distance, 0.0);
}

class EveryKindAndScale : public ::testing::TestWithParam<std::tuple<PairKind, double>> {};

TEST_P(EveryKindAndScale, ExactIsCertifiedAndScalarEqualsSimd) {
  const auto [kind, scale] = GetParam();
  const auto pairs = bench::make_triangle_pairs(kind, 3000, scale, 7);
  DistanceSoA scalar, vector;
  pair_distances(pairs.a, pairs.b, scalar, {Method::kExact, false, {}});
  pair_distances(pairs.a, pairs.b, vector, {Method::kExact, true, {}});
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const Triangle a = pairs.a.get(i), b = pairs.b.get(i);
    const TriangleDistance r = scalar.get(i);
    const double tol = 1e-12 * test::pair_size(a, b);
    ASSERT_TRUE(test::certified(a, b, r, tol)) << name(kind) << " pair " << i << " d=" << r.distance;
    ASSERT_EQ(r.distance, vector.get(i).distance) << "pair " << i;
    ASSERT_EQ(r.p[0], vector.get(i).p[0]);
    ASSERT_EQ(r.q[2], vector.get(i).q[2]);
    if (kind == PairKind::kTouching) {
      ASSERT_NEAR(r.distance, pairs.known_distance[i], tol);
    }
    if (kind == PairKind::kIntersecting) {
      ASSERT_EQ(r.distance, 0.0) << "pair " << i;
      ASSERT_TRUE(r.touching);
    }
  }
}

// Every SIMD target this CPU runs (core/simd_targets.hpp) gives the scalar target's bits, for
// every method: the batches are dispatched at run time, the answers may not depend on it.
TEST_P(EveryKindAndScale, EverySimdTargetGivesTheSameBits) {
  const auto [kind, scale] = GetParam();
  const auto pairs = bench::make_triangle_pairs(kind, 1000, scale, 5);
  const simd::Target before = simd::active_target();
  for (Method m : {Method::kExact, Method::kPenalty, Method::kHybridPair, Method::kHybridBatch}) {
    simd::set_active_target(simd::supported_targets().front());  // scalar where the build holds it
    DistanceSoA want;
    pair_distances(pairs.a, pairs.b, want, {m, true, {}});
    for (simd::Target t : simd::supported_targets()) {
      simd::set_active_target(t);
      DistanceSoA got;
      pair_distances(pairs.a, pairs.b, got, {m, true, {}});
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        ASSERT_EQ(got.distance[k], want.distance[k]) << simd::target_name(t) << " " << to_string(m) << " pair " << k;
        ASSERT_EQ(got.px[k], want.px[k]);
        ASSERT_EQ(got.qz[k], want.qz[k]);
        ASSERT_EQ(got.flags[k], want.flags[k]);
      }
    }
  }
  simd::set_active_target(before);
}

TEST_P(EveryKindAndScale, PenaltyIsRightWhenItSaysSoAndHybridsAlwaysAre) {
  const auto [kind, scale] = GetParam();
  const auto pairs = bench::make_triangle_pairs(kind, 3000, scale, 11);
  DistanceSoA exact, pen, pen_scalar, pair, batch;
  pair_distances(pairs.a, pairs.b, exact, {Method::kExact, true, {}});
  pair_distances(pairs.a, pairs.b, pen, {Method::kPenalty, true, {}});
  pair_distances(pairs.a, pairs.b, pen_scalar, {Method::kPenalty, false, {}});
  const BatchStats sp = pair_distances(pairs.a, pairs.b, pair, {Method::kHybridPair, true, {}});
  const BatchStats sb = pair_distances(pairs.a, pairs.b, batch, {Method::kHybridBatch, true, {}});
  EXPECT_EQ(sp.penalty_failures, sb.penalty_failures);
  EXPECT_GE(sb.recomputed, sp.recomputed);
  const PenaltyParameters prm;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const Triangle a = pairs.a.get(i), b = pairs.b.get(i);
    const double size = test::pair_size(a, b);
    const double d = exact.distance[i];
    // The tolerance the certificate guarantees: relative gap, or touching below 1e-9·size.
    const double tol = prm.relative_gap * d + prm.touching * size + 1e-12 * size;
    ASSERT_EQ(pen.distance[i], pen_scalar.distance[i]) << "pair " << i;
    ASSERT_EQ(pen.flags[i], pen_scalar.flags[i]);
    const TriangleDistance p = pen.get(i);
    EXPECT_GE(p.distance, d - 1e-12 * size) << "penalty's points lie on the triangles";
    if (p.converged) {
      ASSERT_NEAR(p.distance, d, tol) << name(kind) << " pair " << i;
    }
    for (const DistanceSoA* h : {&pair, &batch}) ASSERT_NEAR(h->distance[i], d, tol) << "pair " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(TriangleDistance, EveryKindAndScale,
                         ::testing::Combine(::testing::ValuesIn(kKinds), ::testing::ValuesIn(kScales)));

TEST(PenaltyDistance, ConvergesOnMostGenericPairs) {
  // Not a promise of the method, a guard against a regression that makes every pair fall back.
  const auto pairs = bench::make_triangle_pairs(PairKind::kRandom, 4000, 1.0, 3);
  DistanceSoA out;
  const BatchStats s = pair_distances(pairs.a, pairs.b, out, {Method::kPenalty, true, {}});
  EXPECT_LT(static_cast<double>(s.penalty_failures), 0.2 * static_cast<double>(s.pairs));
}

TEST(OneToMany, EqualsThePairwiseRunWithTheFirstTriangleRepeated) {
  const auto pairs = bench::make_triangle_pairs(PairKind::kRandom, 37, 1.0, 5);
  const Triangle a = pairs.a.get(0);
  TriangleSoA repeated(pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) repeated.set(i, a);
  for (Method m : {Method::kExact, Method::kPenalty, Method::kHybridPair, Method::kHybridBatch}) {
    DistanceSoA one, many;
    one_to_many(a, pairs.b, one, {m, true, {}});
    pair_distances(repeated, pairs.b, many, {m, true, {}});
    for (std::size_t i = 0; i < pairs.size(); ++i) ASSERT_EQ(one.distance[i], many.distance[i]) << to_string(m);
  }
}

TEST(HybridBatch, BelowTheThresholdFailuresAreRecomputedPairByPair) {
  const auto pairs = bench::make_triangle_pairs(PairKind::kRandom, 4000, 1.0, 9);  // a few % fail the certificate
  DistanceSoA per_pair, whole, never;
  BatchOptions o{Method::kHybridBatch, true, {}};
  const BatchStats sw = pair_distances(pairs.a, pairs.b, whole, o);
  o.batch_threshold = kBatch;  // never whole batches: the per-pair hybrid
  const BatchStats sn = pair_distances(pairs.a, pairs.b, never, o);
  const BatchStats sp = pair_distances(pairs.a, pairs.b, per_pair, {Method::kHybridPair, true, {}});
  EXPECT_GT(sw.recomputed, sn.recomputed);
  EXPECT_EQ(sn.recomputed, sp.recomputed);
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    ASSERT_EQ(never.distance[i], per_pair.distance[i]) << i;
    // Whole batches replace converged penalty answers by exact ones: equal within the certificate.
    ASSERT_NEAR(whole.distance[i], per_pair.distance[i], 1e-6 * per_pair.distance[i] + 1e-9) << i;
  }
}

TEST(PairDistances, RefusesArraysOfDifferentLength) {
  TriangleSoA a(3), b(4);
  DistanceSoA out;
  EXPECT_THROW(pair_distances(a, b, out, {}), Error);
}

TEST(Method, NamesRoundTrip) {
  for (const char* n : {"exact", "penalty", "hybrid-pair", "hybrid-batch"})
    EXPECT_EQ(to_string(*parse_method(n)), n);
  EXPECT_FALSE(parse_method("brute").has_value());
}

}  // namespace
}  // namespace cascade::narrowphase

namespace cascade::narrowphase {
namespace {

TEST(PointToMany, MatchesAnIndependentPointTriangleDistance) {
  for (bench::PairKind kind : {bench::PairKind::kRandom, bench::PairKind::kDegenerate}) {
    const auto pairs = bench::make_triangle_pairs(kind, 997, 1.0, 21);
    AlignedVector<double> d;
    const Triangle probe = pairs.a.get(0);
    for (int k = 0; k < 3; ++k) {
      point_to_many(probe.v[k], pairs.b.view(), d);
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        const double expected = test::point_triangle({probe.v[k][0], probe.v[k][1], probe.v[k][2]}, pairs.b.get(i));
        ASSERT_NEAR(d[i], expected, 1e-13) << i;
        ASSERT_NEAR(point_triangle_distance(probe.v[k], pairs.b.get(i)), expected, 1e-13) << i;
      }
    }
  }
}

}  // namespace
}  // namespace cascade::narrowphase
