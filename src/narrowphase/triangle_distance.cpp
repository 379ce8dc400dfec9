#include "cascade/narrowphase/triangle_distance.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "cascade/core/error.hpp"

namespace cascade::narrowphase {

using kernel::Closest;
using kernel::Tri;
using kernel::V3;
using simd::Vec;

namespace {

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
void store_closest(DistanceSoA& out, std::size_t i, const Closest<V>& c, unsigned extra_flags,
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

template <class A>
BatchStats dispatch(const A& a, const TriangleView& b, DistanceSoA& out, const BatchOptions& o) {
  return o.simd ? run<Vec>(a, b, out, o) : run_scalar(a, b, out, o);
}

TriangleDistance to_distance(const Closest<double>& c, bool converged) {
  TriangleDistance d;
  d.distance = std::sqrt(c.d2);
  d.p[0] = c.p.x, d.p[1] = c.p.y, d.p[2] = c.p.z;
  d.q[0] = c.q.x, d.q[1] = c.q.y, d.q[2] = c.q.z;
  d.touching = c.touching;
  d.converged = converged;
  return d;
}

Tri<double> to_tri(const Triangle& t) {
  Tri<double> r;
  for (int k = 0; k < 3; ++k) r.v[k] = {t.v[k][0], t.v[k][1], t.v[k][2]};
  return r;
}

}  // namespace

TriangleDistance exact_distance(const Triangle& a, const Triangle& b) {
  return to_distance(kernel::exact(to_tri(a), to_tri(b)), true);
}

TriangleDistance penalty_distance(const Triangle& a, const Triangle& b,
                                  const PenaltyParameters& parameters) {
  const auto r = kernel::penalty(to_tri(a), to_tri(b), parameters);
  return to_distance(r.closest, r.converged);
}

double point_triangle_distance(const double p[3], const Triangle& t) {
  return std::sqrt(kernel::point_triangle_d2(V3<double>{p[0], p[1], p[2]}, to_tri(t)));
}

void point_to_many(const double p[3], const TriangleView& t, AlignedVector<double>& out) {
  resize_for_overwrite(out, padded(t.size));
  const FromSoA tris{t};
  const V3<Vec> P{Vec(p[0]), Vec(p[1]), Vec(p[2])};
  for (std::size_t i = 0; i < t.size; i += Vec::kLanes)
    store(out.data() + i, simd::vsqrt(kernel::point_triangle_d2(P, tris.get<Vec>(i))));
}

std::string_view to_string(Method m) {
  switch (m) {
    case Method::kExact: return "exact";
    case Method::kPenalty: return "penalty";
    case Method::kHybridPair: return "hybrid-pair";
    case Method::kHybridBatch: return "hybrid-batch";
  }
  return "?";
}

std::optional<Method> parse_method(std::string_view name) {
  for (Method m : {Method::kExact, Method::kPenalty, Method::kHybridPair, Method::kHybridBatch})
    if (to_string(m) == name) return m;
  return std::nullopt;
}

void TriangleSoA::resize(std::size_t n) {
  n_ = n;
  for (auto& c : c_) c.assign(padded(n), 0.0);  // padding: degenerate triangles at the origin
}

void TriangleSoA::reserve_grow(std::size_t n) {
  if (n <= n_) return;
  for (auto& c : c_) c.resize(padded(n), 0.0);
  n_ = n;
}

void TriangleSoA::set(std::size_t i, const Triangle& t) {
  for (int k = 0; k < 9; ++k) c_[k][i] = t.v[k / 3][k % 3];
}

Triangle TriangleSoA::get(std::size_t i) const {
  Triangle t;
  for (int k = 0; k < 9; ++k) t.v[k / 3][k % 3] = c_[k][i];
  return t;
}

void DistanceSoA::resize(std::size_t n) {
  const std::size_t m = padded(n);
  for (auto* v : {&distance, &px, &py, &pz, &qx, &qy, &qz}) resize_for_overwrite(*v, m);
  resize_for_overwrite(flags, m);
}

TriangleDistance DistanceSoA::get(std::size_t i) const {
  TriangleDistance d;
  d.distance = distance[i];
  d.p[0] = px[i], d.p[1] = py[i], d.p[2] = pz[i];
  d.q[0] = qx[i], d.q[1] = qy[i], d.q[2] = qz[i];
  d.touching = (flags[i] & kTouching) != 0;
  d.converged = (flags[i] & kConverged) != 0;
  return d;
}

BatchStats pair_distances(const TriangleSoA& a, const TriangleSoA& b, DistanceSoA& out,
                          const BatchOptions& options) {
  if (a.size() != b.size())
    throw Error("pair_distances: " + std::to_string(a.size()) + " first triangles but " +
                std::to_string(b.size()) + " second ones");
  return dispatch(FromSoA{a.view()}, b.view(), out, options);
}

BatchStats pair_distances(const TriangleView& a, const TriangleView& b, DistanceSoA& out,
                          const BatchOptions& options) {
  if (a.size != b.size)
    throw Error("pair_distances: " + std::to_string(a.size) + " first triangles but " + std::to_string(b.size) +
                " second ones");
  return dispatch(FromSoA{a}, b, out, options);
}

BatchStats one_to_many(const Triangle& a, const TriangleSoA& b, DistanceSoA& out,
                       const BatchOptions& options) {
  return dispatch(Broadcast{a}, b.view(), out, options);
}

BatchStats one_to_many(const Triangle& a, const TriangleView& b, DistanceSoA& out,
                       const BatchOptions& options) {
  return dispatch(Broadcast{a}, b, out, options);
}

TriangleView TriangleSoA::view(std::size_t begin, std::size_t count) const {
  if (begin % kBatch != 0 || begin + count > n_) throw Error("TriangleSoA::view: misaligned or out of range");
  TriangleView v{};
  for (int k = 0; k < 9; ++k) v.c[k] = c_[k].data() + begin;
  v.size = count;
  return v;
}

}  // namespace cascade::narrowphase
