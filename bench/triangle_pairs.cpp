#include "triangle_pairs.hpp"

#include <algorithm>
#include <cmath>

#include "cascade/core/random.hpp"
#include "cascade/geometry/shapes.hpp"

namespace cascade::bench {

using narrowphase::Triangle;

namespace {

struct P3 {
  double x, y, z;
};
P3 operator+(P3 a, P3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
P3 operator-(P3 a, P3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
P3 operator*(P3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(P3 a, P3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
P3 cross(P3 a, P3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
P3 unit(P3 a) { return a * (1.0 / std::sqrt(dot(a, a))); }

P3 random_point(Random& rng, double lo, double hi) {
  return {rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)};
}
P3 random_direction(Random& rng) {
  return unit(P3{rng.normal(), rng.normal(), rng.normal()});
}

Triangle make(P3 a, P3 b, P3 c) {
  return Triangle{{{a.x, a.y, a.z}, {b.x, b.y, b.z}, {c.x, c.y, c.z}}};
}
P3 vertex(const Triangle& t, int k) { return {t.v[k][0], t.v[k][1], t.v[k][2]}; }

/// A triangle with vertices uniform in [0, 1)³ · scale, not too thin (min height ≥ 5 % of
/// the longest edge) so that "random" means generic.
Triangle generic_triangle(Random& rng, double scale) {
  for (;;) {
    const P3 a = random_point(rng, 0, scale), b = random_point(rng, 0, scale),
             c = random_point(rng, 0, scale);
    const double area2 = std::sqrt(dot(cross(b - a, c - a), cross(b - a, c - a)));
    const double longest = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
    if (area2 / longest > 0.05) return make(a, b, c);
  }
}

/// Rotation of p about the unit axis k through the origin by angle θ (Rodrigues).
P3 rotate(P3 p, P3 k, double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  return p * c + cross(k, p) * s + k * (dot(k, p) * (1 - c));
}

/// A point inside t, bounded away from its edges (barycentric coordinates ≥ 3 %).
P3 interior_point(Random& rng, const Triangle& t) {
  double u = rng.uniform(), v = rng.uniform();
  if (u + v > 1) u = 1 - u, v = 1 - v;
  u = 1.0 / 3 + 0.9 * (u - 1.0 / 3), v = 1.0 / 3 + 0.9 * (v - 1.0 / 3);
  const P3 a = vertex(t, 0);
  return a + (vertex(t, 1) - a) * u + (vertex(t, 2) - a) * v;
}

}  // namespace

namespace {

/// Every triangle pair of two granulates in random poses, bounding spheres overlapping 0-10 %.
TrianglePairs particle_pairs(std::size_t n, double scale, std::uint64_t seed) {
  Random rng(seed);
  TrianglePairs out;
  out.a.resize(n);
  out.b.resize(n);
  const geometry::TriangleMesh ga = geometry::granulate(26, scale, seed), gb = geometry::granulate(26, scale, seed + 1);
  std::size_t i = 0;
  while (i < n) {
    const P3 axis_a = random_direction(rng), axis_b = random_direction(rng);
    const double angle_a = rng.uniform(0, 6.3), angle_b = rng.uniform(0, 6.3);
    const P3 offset = random_direction(rng) * (2 * scale * rng.uniform(0.9, 1.0));
    auto place = [&](const geometry::TriangleMesh& m, const std::array<std::uint32_t, 3>& t, P3 axis, double angle, P3 shift) {
      P3 v[3];
      for (int k = 0; k < 3; ++k) {
        const auto& p = m.vertices[t[static_cast<std::size_t>(k)]];
        v[k] = rotate({p[0], p[1], p[2]}, axis, angle) + shift;
      }
      return make(v[0], v[1], v[2]);
    };
    for (const auto& ta : ga.triangles)
      for (const auto& tb : gb.triangles) {
        if (i == n) break;
        out.a.set(i, place(ga, ta, axis_a, angle_a, {0, 0, 0}));
        out.b.set(i, place(gb, tb, axis_b, angle_b, offset));
        ++i;
      }
  }
  return out;
}

}  // namespace

TrianglePairs make_triangle_pairs(PairKind kind, std::size_t n, double scale, std::uint64_t seed) {
  if (kind == PairKind::kParticles) return particle_pairs(n, scale, seed);
  Random rng(seed);
  TrianglePairs out;
  out.a.resize(n);
  out.b.resize(n);
  if (kind == PairKind::kTouching) out.known_distance.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Triangle a = generic_triangle(rng, scale);
    const P3 a0 = vertex(a, 0);
    const P3 normal = unit(cross(vertex(a, 1) - a0, vertex(a, 2) - a0));
    Triangle b{};
    switch (kind) {
      case PairKind::kRandom: {  // offsets up to 1.5 sizes: far, near and intersecting pairs
        const Triangle t = generic_triangle(rng, scale);
        const P3 shift = random_point(rng, -0.75 * scale, 0.75 * scale);
        b = make(vertex(t, 0) + shift, vertex(t, 1) + shift, vertex(t, 2) + shift);
        break;
      }
      case PairKind::kNearParallel: {  // a copy tilted by 1e-10 .. 1e-4 rad, lifted and slid
        const double theta = std::pow(10.0, rng.uniform(-10, -4));
        const P3 axis = random_direction(rng);
        const P3 lift = normal * (scale * std::pow(10.0, rng.uniform(-6, -1))) +
                        (vertex(a, 1) - a0) * rng.uniform(-0.5, 0.5);
        P3 v[3];
        for (int k = 0; k < 3; ++k) v[k] = a0 + rotate(vertex(a, k) - a0, axis, theta) + lift;
        b = make(v[0], v[1], v[2]);
        break;
      }
      case PairKind::kTouching: {  // one vertex of b at height h over a's interior, b above it
        const double h = rng.uniform() < 0.25 ? 0.0 : scale * std::pow(10.0, rng.uniform(-9, -1));
        const P3 x = interior_point(rng, a);
        const P3 b0 = x + normal * h;
        P3 v[2];
        for (auto& p : v) {
          P3 d = random_direction(rng);
          if (dot(d, normal) < 0.2) d = unit(d + normal * (0.2 - dot(d, normal) + 0.3));
          p = b0 + d * (scale * rng.uniform(0.2, 1.0));
        }
        b = make(b0, v[0], v[1]);
        out.known_distance[i] = h;
        break;
      }
      case PairKind::kIntersecting: {  // b's first edge pierces a's interior along the normal
        const P3 x = interior_point(rng, a);
        const P3 tangent = unit(cross(normal, random_direction(rng)));
        const P3 b0 = x + normal * (scale * rng.uniform(0.01, 0.5));
        const P3 b1 = x - normal * (scale * rng.uniform(0.01, 0.5));
        const P3 b2 = x + tangent * (scale * rng.uniform(0.1, 1.0)) +
                      normal * (scale * rng.uniform(-0.5, 0.5));
        b = make(b0, b1, b2);
        break;
      }
      case PairKind::kParticles:
        break;  // handled above
      case PairKind::kDegenerate: {  // needles and zero-area triangles near a
        const P3 c = interior_point(rng, a) + normal * (scale * rng.uniform(-0.2, 0.2));
        const P3 d = random_direction(rng) * (scale * rng.uniform(0.1, 1.0));
        const int which = static_cast<int>(rng.next() % 3);
        if (which == 0) b = make(c, c, c + d);                                  // two equal vertices
        else if (which == 1) b = make(c, c + d * 0.3, c + d);                   // collinear
        else b = make(c, c + d * 1e-12, c + random_direction(rng) * scale * 0.5);  // needle
        break;
      }
    }
    out.a.set(i, a);
    out.b.set(i, b);
  }
  return out;
}

}  // namespace cascade::bench
