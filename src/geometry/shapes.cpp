#include "cascade/geometry/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"

namespace cascade::geometry {

namespace {

Vec3 scaled(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3 unit(const Vec3& a) { return scaled(a, 1 / std::sqrt(dot(a, a))); }

}  // namespace

TriangleMesh icosphere(int level, double radius) {
  if (level < 0 || level > 8) throw Error("icosphere: subdivision level must be in [0, 8], got " + std::to_string(level));
  if (!(radius > 0)) throw Error("icosphere: radius must be positive");
  const double g = (1 + std::sqrt(5.0)) / 2;
  TriangleMesh m;
  m.vertices = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  for (Vec3& v : m.vertices) v = unit(v);
  m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoint;
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, fresh] = midpoint.try_emplace({key.first, key.second}, 0);
      if (fresh) {
        const Vec3& p = m.vertices[a];
        const Vec3& q = m.vertices[b];
        m.vertices.push_back(unit({p[0] + q[0], p[1] + q[1], p[2] + q[2]}));
        it->second = static_cast<std::uint32_t>(m.vertices.size() - 1);
      }
      return it->second;
    };
    std::vector<std::array<std::uint32_t, 3>> finer;
    finer.reserve(4 * m.triangles.size());
    for (const auto& t : m.triangles) {
      const std::uint32_t a = mid(t[0], t[1]), b = mid(t[1], t[2]), c = mid(t[2], t[0]);
      finer.push_back({t[0], a, c});
      finer.push_back({t[1], b, a});
      finer.push_back({t[2], c, b});
      finer.push_back({a, b, c});
    }
    m.triangles = std::move(finer);
  }
  for (Vec3& v : m.vertices) v = scaled(v, radius);
  return m;
}

TriangleMesh box(const Vec3& h) {
  if (!(h[0] > 0 && h[1] > 0 && h[2] > 0)) throw Error("box: half extents must be positive");
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? h[0] : -h[0], i & 2 ? h[1] : -h[1], i & 4 ? h[2] : -h[2]});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},   // z = −h, z = +h
                 {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},   // y = −h, y = +h
                 {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};  // x = −h, x = +h
  return m;
}

TriangleMesh convex_hull(const std::vector<Vec3>& pts) {
  // Incremental hull (O(n²), meant for the tens to hundreds of points of a particle).
  const std::size_t n = pts.size();
  if (n < 4) throw Error("convex_hull: need at least 4 points");
  double extent = 0;
  for (const Vec3& p : pts) extent = std::max({extent, std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
  const double eps = 1e-12 * extent;
  // A first tetrahedron from four points in general position.
  std::size_t i0 = 0, i1 = n, i2 = n, i3 = n;
  for (std::size_t i = 1; i < n && i1 == n; ++i)
    if (std::sqrt(dot(sub(pts[i], pts[i0]), sub(pts[i], pts[i0]))) > eps) i1 = i;
  for (std::size_t i = 1; i < n && i1 < n && i2 == n; ++i) {
    const Vec3 c = cross(sub(pts[i1], pts[i0]), sub(pts[i], pts[i0]));
    if (std::sqrt(dot(c, c)) > eps * extent) i2 = i;
  }
  Vec3 normal{};
  for (std::size_t i = 1; i < n && i2 < n && i3 == n; ++i) {
    normal = cross(sub(pts[i1], pts[i0]), sub(pts[i2], pts[i0]));
    if (std::abs(dot(normal, sub(pts[i], pts[i0]))) > eps * extent * extent) i3 = i;
  }
  if (i3 == n) throw Error("convex_hull: the points are coplanar (or fewer than 4 distinct)");
  struct Face {
    std::uint32_t v[3];
    Vec3 n;
    double offset;
    bool alive;
  };
  std::vector<Face> faces;
  auto add_face = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const Vec3 nn = cross(sub(pts[b], pts[a]), sub(pts[c], pts[a]));
    faces.push_back({{a, b, c}, nn, dot(nn, pts[a]), true});
  };
  auto a = static_cast<std::uint32_t>(i0), b = static_cast<std::uint32_t>(i1), c = static_cast<std::uint32_t>(i2),
       d = static_cast<std::uint32_t>(i3);
  if (dot(normal, sub(pts[d], pts[a])) > 0) std::swap(b, c);  // (a, b, c) faces away from d
  add_face(a, b, c);
  add_face(a, d, b);
  add_face(b, d, c);
  add_face(c, d, a);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> horizon;
  for (std::size_t p = 0; p < n; ++p) {
    if (p == i0 || p == i1 || p == i2 || p == i3) continue;
    horizon.clear();
    bool visible_any = false;
    for (Face& f : faces) {
      if (!f.alive) continue;
      const double len = std::sqrt(dot(f.n, f.n));
      if (dot(f.n, pts[p]) - f.offset > eps * len) {  // p sees this face: it goes
        f.alive = false;
        visible_any = true;
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t u = f.v[k], w = f.v[(k + 1) % 3];
          // An edge seen from both sides is interior to the visible region and cancels.
          auto twin = horizon.find({w, u});
          if (twin != horizon.end()) horizon.erase(twin);
          else horizon[{u, w}] = 1;
        }
      }
    }
    if (!visible_any) continue;  // inside the hull
    for (const auto& [edge, one] : horizon) add_face(edge.first, edge.second, static_cast<std::uint32_t>(p));
  }
  // Compact: keep the used points only.
  TriangleMesh m;
  std::vector<std::uint32_t> index(n, UINT32_MAX);
  for (const Face& f : faces) {
    if (!f.alive) continue;
    std::array<std::uint32_t, 3> t{};
    for (int k = 0; k < 3; ++k) {
      if (index[f.v[k]] == UINT32_MAX) {
        index[f.v[k]] = static_cast<std::uint32_t>(m.vertices.size());
        m.vertices.push_back(pts[f.v[k]]);
      }
      t[k] = index[f.v[k]];
    }
    m.triangles.push_back(t);
  }
  return m;
}

TriangleMesh granulate(int points, double radius, std::uint64_t seed) {
  if (points < 4 || points > kMaxGranulatePoints)
    throw Error("granulate: points must lie in 4 .. " + std::to_string(kMaxGranulatePoints) + ", got " + std::to_string(points));
  if (!(radius > 0)) throw Error("granulate: radius must be positive");
  Random rng(seed);
  std::vector<Vec3> pts(static_cast<std::size_t>(points));
  for (Vec3& p : pts) {
    const Vec3 dir = unit({rng.normal(), rng.normal(), rng.normal()});
    p = scaled(dir, radius * rng.uniform(0.75, 1.0));
  }
  return convex_hull(pts);
}

}  // namespace cascade::geometry
