#pragma once
/// \file The point of a triangle closest to a point, and which feature of the triangle it lies
/// on (a vertex, an edge or the face): what a sphere–mesh contact needs to tell one contact
/// from the same contact seen through a neighbouring triangle. Voronoi regions of the triangle
/// (Ericson, Real-Time Collision Detection, 2005, §5.1.5), scalar.

#include <cstdint>

#include "cascade/core/math.hpp"

namespace cascade::narrowphase {

/// Where on triangle (a, b, c) the closest point lies.
enum class TriangleFeature : std::uint8_t {
  kVertexA, kVertexB, kVertexC,
  kEdgeAB, kEdgeBC, kEdgeCA,
  kFace,
};

struct ClosestOnTriangle {
  Vec3 point;
  TriangleFeature feature;
};

/// The point of triangle (a, b, c) closest to p. A degenerate triangle (an edge or a point)
/// gives the closest point of what it degenerates to, classified as an edge or a vertex.
[[nodiscard]] inline ClosestOnTriangle closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  auto along = [](const Vec3& o, const Vec3& d, double t) { return Vec3{o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]}; };
  const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, TriangleFeature::kVertexA};
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, TriangleFeature::kVertexB};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return {along(a, ab, d1 / (d1 - d3)), TriangleFeature::kEdgeAB};
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, TriangleFeature::kVertexC};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return {along(a, ac, d2 / (d2 - d6)), TriangleFeature::kEdgeCA};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return {along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))), TriangleFeature::kEdgeBC};
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) return {a, TriangleFeature::kVertexA};  // degenerate: (nearly) no area
  const double v = vb / sum, w = vc / sum;
  return {{a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w, a[2] + ab[2] * v + ac[2] * w},
          TriangleFeature::kFace};
}

}  // namespace cascade::narrowphase
