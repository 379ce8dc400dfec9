#include "cascade/narrowphase/triangle_distance.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "cascade/core/error.hpp"
#include "cascade/core/simd_targets.hpp"

namespace cascade::narrowphase {

using kernel::Closest;
using kernel::Tri;
using kernel::V3;

// The batches of each SIMD target (triangle_batches.inl), the active one called.
template <simd::Target T>
struct TriangleBatches;

}  // namespace cascade::narrowphase

#define CASCADE_SIMD_KERNELS "triangle_batches.inl"
#include "cascade/core/simd_foreach_target.inl"

namespace cascade::narrowphase {

namespace {

constexpr std::size_t padded(std::size_t n) { return (n + kBatch - 1) / kBatch * kBatch; }

TriangleDistance to_distance(const Closest<double>& c, bool converged) {
  TriangleDistance d;
  d.distance = std::sqrt(c.d2);
  d.p[0] = c.p.x, d.p[1] = c.p.y, d.p[2] = c.p.z;
  d.q[0] = c.q.x, d.q[1] = c.q.y, d.q[2] = c.q.z;
  d.touching = c.touching;
  d.converged = converged;
  return d;
}

// f(TriangleBatches<active target>{}).
template <class F>
BatchStats with_target(F&& f) {
  return simd::with_active_target([&](auto target) { return f(TriangleBatches<decltype(target)::value>{}); });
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
  simd::with_active_target([&](auto target) { TriangleBatches<decltype(target)::value>::point_to_many(p, t, out); });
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
  return with_target([&](auto k) { return k.pairs(a.view(), b.view(), out, options); });
}

BatchStats pair_distances(const TriangleView& a, const TriangleView& b, DistanceSoA& out,
                          const BatchOptions& options) {
  if (a.size != b.size)
    throw Error("pair_distances: " + std::to_string(a.size) + " first triangles but " + std::to_string(b.size) +
                " second ones");
  return with_target([&](auto k) { return k.pairs(a, b, out, options); });
}

BatchStats one_to_many(const Triangle& a, const TriangleSoA& b, DistanceSoA& out,
                       const BatchOptions& options) {
  return with_target([&](auto k) { return k.one_to_many(a, b.view(), out, options); });
}

BatchStats one_to_many(const Triangle& a, const TriangleView& b, DistanceSoA& out,
                       const BatchOptions& options) {
  return with_target([&](auto k) { return k.one_to_many(a, b, out, options); });
}

TriangleView TriangleSoA::view(std::size_t begin, std::size_t count) const {
  if (begin % kBatch != 0 || begin + count > n_) throw Error("TriangleSoA::view: misaligned or out of range");
  TriangleView v{};
  for (int k = 0; k < 9; ++k) v.c[k] = c_[k].data() + begin;
  v.size = count;
  return v;
}

}  // namespace cascade::narrowphase
