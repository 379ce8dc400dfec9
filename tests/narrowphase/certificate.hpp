#pragma once
/// \file An independent check of a triangle-distance answer (d, p, q): p lies on A, q on B,
/// |p − q| = d, and the separation of A and B along n = p − q is d (weak duality: no pair of
/// points is closer than the separation along any direction). All four together prove that d
/// is the distance, without a second distance routine.

#include <algorithm>
#include <cmath>

#include "cascade/narrowphase/triangle_distance.hpp"

namespace cascade::test {

struct D3 {
  double x, y, z;
};
inline D3 sub(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline double dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline D3 cross(D3 a, D3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline D3 vertex(const narrowphase::Triangle& t, int k) { return {t.v[k][0], t.v[k][1], t.v[k][2]}; }

/// Distance of point p to the segment [a, b].
inline double point_segment(D3 p, D3 a, D3 b) {
  const D3 ab = sub(b, a);
  const double len2 = dot(ab, ab);
  const double s = len2 > 0 ? std::clamp(dot(sub(p, a), ab) / len2, 0.0, 1.0) : 0.0;
  const D3 c{a.x + ab.x * s, a.y + ab.y * s, a.z + ab.z * s};
  const D3 w = sub(p, c);
  return std::sqrt(dot(w, w));
}

/// Distance of point p to triangle t (face projection when inside, else the nearest edge).
inline double point_triangle(D3 p, const narrowphase::Triangle& t) {
  const D3 a = vertex(t, 0), b = vertex(t, 1), c = vertex(t, 2);
  double best = std::min({point_segment(p, a, b), point_segment(p, b, c), point_segment(p, c, a)});
  const D3 n = cross(sub(b, a), sub(c, a));
  const double n2 = dot(n, n);
  if (n2 > 0) {
    const double h = dot(n, sub(p, a)) / n2;
    const D3 x{p.x - n.x * h, p.y - n.y * h, p.z - n.z * h};
    const bool in = dot(cross(sub(b, a), sub(x, a)), n) >= 0 && dot(cross(sub(c, b), sub(x, b)), n) >= 0 &&
                    dot(cross(sub(a, c), sub(x, c)), n) >= 0;
    if (in) best = std::min(best, std::abs(h) * std::sqrt(n2));
  }
  return best;
}

/// The size of a pair: its longest edge.
inline double pair_size(const narrowphase::Triangle& a, const narrowphase::Triangle& b) {
  double s = 0;
  for (const auto* t : {&a, &b})
    for (int k = 0; k < 3; ++k) {
      const D3 e = sub(vertex(*t, (k + 1) % 3), vertex(*t, k));
      s = std::max(s, dot(e, e));
    }
  return std::sqrt(s);
}

/// Whether (d, p, q) is the distance of a and b to within tol (absolute).
inline bool certified(const narrowphase::Triangle& a, const narrowphase::Triangle& b,
                      const narrowphase::TriangleDistance& r, double tol) {
  const D3 p{r.p[0], r.p[1], r.p[2]}, q{r.q[0], r.q[1], r.q[2]};
  if (point_triangle(p, a) > tol || point_triangle(q, b) > tol) return false;
  const D3 n = sub(p, q);
  const double len = std::sqrt(dot(n, n));
  if (std::abs(len - r.distance) > tol) return false;
  if (len <= tol) return true;  // p = q lies on both: they touch
  // The best separation over candidate directions: n itself, the face normals, the common
  // perpendiculars of edge pairs. Each gives a valid lower bound; near-parallel features,
  // whose closest points are ill-determined (so n is off), have one of the others as the
  // optimal direction. Measured from p to limit rounding.
  D3 dirs[12] = {n, cross(sub(vertex(a, 1), vertex(a, 0)), sub(vertex(a, 2), vertex(a, 0))),
                 cross(sub(vertex(b, 1), vertex(b, 0)), sub(vertex(b, 2), vertex(b, 0)))};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      dirs[3 + 3 * i + j] = cross(sub(vertex(a, (i + 1) % 3), vertex(a, i)),
                                  sub(vertex(b, (j + 1) % 3), vertex(b, j)));
  double separation = -INFINITY, reach = 0;
  for (int k = 0; k < 3; ++k)
    reach = std::max({reach, std::sqrt(dot(sub(vertex(a, k), p), sub(vertex(a, k), p))),
                      std::sqrt(dot(sub(vertex(b, k), p), sub(vertex(b, k), p)))});
  for (int d = 0; d < 12; ++d) {
    D3 u = dirs[d];
    const double ul = std::sqrt(dot(u, u));
    if (!(ul > 0)) continue;
    const double sign = dot(u, n) < 0 ? -1.0 : 1.0;
    u = {u.x * sign / ul, u.y * sign / ul, u.z * sign / ul};
    double min_a = INFINITY, max_b = -INFINITY;
    for (int k = 0; k < 3; ++k) {
      min_a = std::min(min_a, dot(u, sub(vertex(a, k), p)));
      max_b = std::max(max_b, dot(u, sub(vertex(b, k), p)));
    }
    separation = std::max(separation, min_a - max_b);
  }
  return separation >= r.distance - tol - 1e-15 * reach;
}

}  // namespace cascade::test
