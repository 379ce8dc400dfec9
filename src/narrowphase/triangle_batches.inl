// The batched triangle distances of one SIMD target: included by triangle_distance.cpp once
// per target (core/simd_foreach_target.inl), every function compiled for that target, with its
// own lanes and kernels. No guard.

namespace cascade {
namespace CASCADE_SIMD_NS {

namespace simd {
#include "cascade/core/simd_lanes.inl"
}  // namespace simd

#include "cascade/narrowphase/triangle_kernels.inl"

namespace triangle_batches {

using ::cascade::narrowphase::BatchOptions;
using ::cascade::narrowphase::BatchStats;
using ::cascade::narrowphase::DistanceSoA;
using ::cascade::narrowphase::kBatch;
using ::cascade::narrowphase::Method;
using ::cascade::narrowphase::PenaltyParameters;
using ::cascade::narrowphase::Triangle;
using ::cascade::narrowphase::TriangleView;
using narrowphase::kernel::Closest;
using narrowphase::kernel::Tri;
using narrowphase::kernel::V3;
using simd::Vec;
namespace kernel = narrowphase::kernel;


constexpr std::size_t padded(std::size_t n) { return (n + kBatch - 1) / kBatch * kBatch; }
static_assert(kBatch % Vec::kLanes == 0, "a batch is a whole number of SIMD vectors");

template <class V>
V load(const double* p);
template <>
double load<double>(const double* p) { return *p; }
template <>
Vec load<Vec>(const double* p) { return Vec::load(p); }

inline void store(double* p, double v) { *p = v; }
inline void store(double* p, Vec v) { v.store(p); }
inline unsigned lane_bits(bool m) { return m ? 1u : 0u; }
inline unsigned lane_bits(simd::Mask m) { return simd::bits(m); }

template <class V>
constexpr std::size_t lanes() {
  if constexpr (std::is_same_v<V, double>) return 1;
  else return V::kLanes;
}

/// Triangles i .. i + lanes − 1 of a packed array.
struct FromSoA {
  TriangleView t;
  template <class V>
  [[nodiscard]] Tri<V> get(std::size_t i) const {
    Tri<V> r;
    for (int k = 0; k < 3; ++k)
      r.v[k] = {load<V>(t.c[3 * k] + i), load<V>(t.c[3 * k + 1] + i), load<V>(t.c[3 * k + 2] + i)};
    return r;
  }
};

/// One triangle, the same in every lane.
struct Broadcast {
  const Triangle& t;
  template <class V>
  [[nodiscard]] Tri<V> get(std::size_t) const {
    Tri<V> r;
    for (int k = 0; k < 3; ++k) r.v[k] = {V(t.v[k][0]), V(t.v[k][1]), V(t.v[k][2])};
    return r;
  }
};

template <class V>
[[gnu::always_inline]] inline void store_closest(DistanceSoA& out, std::size_t i, const Closest<V>& c, unsigned extra_flags,
                   unsigned converged_bits) {
  store(out.distance.data() + i, simd::vsqrt(c.d2));
  store(out.px.data() + i, c.p.x);
  store(out.py.data() + i, c.p.y);
  store(out.pz.data() + i, c.p.z);
  store(out.qx.data() + i, c.q.x);
  store(out.qy.data() + i, c.q.y);
  store(out.qz.data() + i, c.q.z);
  const unsigned touching = lane_bits(c.touching);
  for (std::size_t l = 0; l < lanes<V>(); ++l) {
    unsigned f = extra_flags;
    if (touching >> l & 1u) f |= DistanceSoA::kTouching;
    if (converged_bits >> l & 1u) f |= DistanceSoA::kConverged;
    out.flags[i + l] = static_cast<std::uint8_t>(f);
  }
}

template <class V>
constexpr unsigned all_lanes() {
  return lanes<V>() == 32 ? ~0u : (1u << lanes<V>()) - 1u;
}

/// Exact on lanes i .. i + lanes − 1.
template <class V, class A>
void exact_block(const A& a, const FromSoA& b, std::size_t i, DistanceSoA& out, unsigned flags) {
  store_closest<V>(out, i, kernel::exact(a.template get<V>(i), b.get<V>(i)), flags, all_lanes<V>());
}

/// Penalty on lanes i .. i + lanes − 1; returns the lanes that failed the certificate.
template <class V, class A>
unsigned penalty_block(const A& a, const FromSoA& b, std::size_t i, DistanceSoA& out,
                       const PenaltyParameters& prm) {
  const auto r = kernel::penalty(a.template get<V>(i), b.get<V>(i), prm);
  const unsigned ok = lane_bits(r.converged);
  store_closest<V>(out, i, r.closest, 0, ok);
  return ~ok & all_lanes<V>();
}

template <class V, class A>
BatchStats run(const A& a, const TriangleView& bsoa, DistanceSoA& out, const BatchOptions& o) {
  out.resize(bsoa.size);
  const FromSoA b{bsoa};
  BatchStats stats;
  stats.pairs = bsoa.size;
  const std::size_t n = padded(bsoa.size);
  constexpr std::size_t L = lanes<V>();
  for (std::size_t batch = 0; batch < n; batch += kBatch) {
    if (o.method == Method::kExact) {
      for (std::size_t i = batch; i < batch + kBatch; i += L) exact_block<V>(a, b, i, out, 0);
      continue;
    }
    unsigned failed = 0;  // bit l: pair batch + l
    for (std::size_t i = batch; i < batch + kBatch; i += L)
      failed |= penalty_block<V>(a, b, i, out, o.penalty) << (i - batch);
    // Padding lanes never count: they are not pairs.
    const std::size_t real = std::min(kBatch, bsoa.size - std::min(bsoa.size, batch));
    failed &= real >= 32 ? ~0u : (1u << real) - 1u;
    if (failed == 0) continue;
    const std::size_t failures = static_cast<std::size_t>(__builtin_popcount(failed));
    stats.penalty_failures += failures;
    if (o.method == Method::kHybridPair || (o.method == Method::kHybridBatch && failures <= o.batch_threshold)) {
      for (std::size_t l = 0; l < kBatch; ++l)
        if (failed >> l & 1u) exact_block<double>(a, b, batch + l, out, DistanceSoA::kRecomputed);
      stats.recomputed += failures;
    } else if (o.method == Method::kHybridBatch) {
      for (std::size_t i = batch; i < batch + kBatch; i += L)
        exact_block<V>(a, b, i, out, DistanceSoA::kRecomputed);
      stats.recomputed += real;
    }
  }
  return stats;
}

// The scalar driver must stay scalar: it is the baseline the SIMD figures are compared with.
template <class A>
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("no-tree-vectorize")))
#endif
BatchStats run_scalar(const A& a, const TriangleView& b, DistanceSoA& out, const BatchOptions& o) {
  return run<double>(a, b, out, o);
}

inline void point_to_many(const double p[3], const TriangleView& t, AlignedVector<double>& out) {
  resize_for_overwrite(out, padded(t.size));
  const FromSoA tris{t};
  const V3<Vec> P{Vec(p[0]), Vec(p[1]), Vec(p[2])};
  for (std::size_t i = 0; i < t.size; i += Vec::kLanes)
    store(out.data() + i, simd::vsqrt(kernel::point_triangle_d2(P, tris.get<Vec>(i))));
}

}  // namespace triangle_batches
}  // namespace CASCADE_SIMD_NS

namespace narrowphase {

template <>
struct TriangleBatches<CASCADE_SIMD_TARGET> {
  static BatchStats pairs(const TriangleView& a, const TriangleView& b, DistanceSoA& out, const BatchOptions& o) {
    namespace w = CASCADE_SIMD_NS::triangle_batches;
    return o.simd ? w::run<w::Vec>(w::FromSoA{a}, b, out, o) : w::run_scalar(w::FromSoA{a}, b, out, o);
  }
  static BatchStats one_to_many(const Triangle& a, const TriangleView& b, DistanceSoA& out, const BatchOptions& o) {
    namespace w = CASCADE_SIMD_NS::triangle_batches;
    return o.simd ? w::run<w::Vec>(w::Broadcast{a}, b, out, o) : w::run_scalar(w::Broadcast{a}, b, out, o);
  }
  static void point_to_many(const double p[3], const TriangleView& t, AlignedVector<double>& out) {
    CASCADE_SIMD_NS::triangle_batches::point_to_many(p, t, out);
  }
};

}  // namespace narrowphase
}  // namespace cascade
