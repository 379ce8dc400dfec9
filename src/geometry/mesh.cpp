#include "cascade/geometry/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "cascade/core/error.hpp"

namespace cascade::geometry {

namespace {

std::string triangle_name(std::string_view name, std::size_t t) {
  return std::string(name) + ": triangle " + std::to_string(t);
}

}  // namespace

void validate_mesh(const TriangleMesh& m, std::string_view name) {
  if (m.triangles.empty()) throw Error(std::string(name) + ": the mesh has no triangles");
  const std::size_t nv = m.vertices.size();
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    for (std::uint32_t i : tri)
      if (i >= nv)
        throw Error(triangle_name(name, t) + " uses vertex " + std::to_string(i) + " but there are only " +
                    std::to_string(nv));
    for (const Vec3& v : {m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]})
      if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
        throw Error(triangle_name(name, t) + " has a vertex that is not a finite number");
  }
}

void validate_closed_mesh(const TriangleMesh& m, std::string_view name) {
  validate_mesh(m, name);
  double largest = 0;
  std::vector<double> area(m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    const Vec3 n = cross(sub(m.vertices[tri[1]], m.vertices[tri[0]]), sub(m.vertices[tri[2]], m.vertices[tri[0]]));
    area[t] = 0.5 * std::sqrt(dot(n, n));
    largest = std::max(largest, area[t]);
  }
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || area[t] <= 1e-12 * largest)
      throw Error(triangle_name(name, t) + " is degenerate (zero area)");
  }
  // Closed and consistently oriented: every directed edge (u, v) appears once, and so does
  // its twin (v, u) in the neighbouring triangle.
  std::vector<std::tuple<std::uint32_t, std::uint32_t, std::size_t>> edges;
  edges.reserve(3 * m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) edges.emplace_back(m.triangles[t][k], m.triangles[t][(k + 1) % 3], t);
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 1; i < edges.size(); ++i) {
    const auto [u, v, t] = edges[i];
    const auto [pu, pv, pt] = edges[i - 1];
    if (u == pu && v == pv)
      throw Error(triangle_name(name, t) + " and triangle " + std::to_string(pt) + " run along their shared edge (" +
                  std::to_string(u) + ", " + std::to_string(v) +
                  ") in the same direction: one of them is inverted (or the edge has more than two triangles)");
  }
  for (const auto& [u, v, t] : edges) {
    const auto twin = std::lower_bound(edges.begin(), edges.end(), std::make_tuple(v, u, std::size_t{0}));
    if (twin == edges.end() || std::get<0>(*twin) != v || std::get<1>(*twin) != u)
      throw Error(triangle_name(name, t) + ": its edge (" + std::to_string(u) + ", " + std::to_string(v) +
                  ") has no neighbouring triangle: the mesh is not closed");
  }
  if (mass_properties(m).volume <= 0)
    throw Error(std::string(name) + ": the mesh is inside out (its triangles face inwards; the volume is negative)");
}

MassProperties mass_properties(const TriangleMesh& m) {
  // Integrals of 1, x, y, z, x², y², z², xy, yz, zx over the solid, from surface integrals of
  // each triangle (Eberly, "Polyhedral Mass Properties (Revisited)", 2002), in coordinates
  // relative to the first vertex so that far-off meshes keep their precision.
  const Vec3 origin = m.vertices.empty() ? Vec3{} : m.vertices[0];
  double in[10] = {};
  auto sub_expressions = [](double w0, double w1, double w2, double& f1, double& f2, double& f3, double& g0,
                            double& g1, double& g2) {
    const double t0 = w0 + w1, t1 = w0 * w0, t2 = t1 + w1 * t0;
    f1 = t0 + w2;
    f2 = t2 + w2 * f1;
    f3 = w0 * t1 + w1 * t2 + w2 * f2;
    g0 = f2 + w0 * (f1 + w0);
    g1 = f2 + w1 * (f1 + w1);
    g2 = f2 + w2 * (f1 + w2);
  };
  for (const auto& tri : m.triangles) {
    const Vec3 p0 = sub(m.vertices[tri[0]], origin), p1 = sub(m.vertices[tri[1]], origin),
               p2 = sub(m.vertices[tri[2]], origin);
    const Vec3 d = cross(sub(p1, p0), sub(p2, p0));
    double f1[3], f2[3], f3[3], g0[3], g1[3], g2[3];
    for (int a = 0; a < 3; ++a) sub_expressions(p0[a], p1[a], p2[a], f1[a], f2[a], f3[a], g0[a], g1[a], g2[a]);
    in[0] += d[0] * f1[0];
    in[1] += d[0] * f2[0];
    in[2] += d[1] * f2[1];
    in[3] += d[2] * f2[2];
    in[4] += d[0] * f3[0];
    in[5] += d[1] * f3[1];
    in[6] += d[2] * f3[2];
    in[7] += d[0] * (p0[1] * g0[0] + p1[1] * g1[0] + p2[1] * g2[0]);
    in[8] += d[1] * (p0[2] * g0[1] + p1[2] * g1[1] + p2[2] * g2[1]);
    in[9] += d[2] * (p0[0] * g0[2] + p1[0] * g1[2] + p2[0] * g2[2]);
  }
  const double mult[10] = {1.0 / 6, 1.0 / 24, 1.0 / 24, 1.0 / 24, 1.0 / 60, 1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (int i = 0; i < 10; ++i) in[i] *= mult[i];
  MassProperties mp;
  mp.volume = in[0];
  if (!(std::abs(mp.volume) > 0)) return mp;
  const Vec3 c{in[1] / in[0], in[2] / in[0], in[3] / in[0]};
  const double v = in[0];
  Mat3& I = mp.inertia;
  I[0][0] = in[5] + in[6] - v * (c[1] * c[1] + c[2] * c[2]);
  I[1][1] = in[4] + in[6] - v * (c[2] * c[2] + c[0] * c[0]);
  I[2][2] = in[4] + in[5] - v * (c[0] * c[0] + c[1] * c[1]);
  I[0][1] = I[1][0] = -(in[7] - v * c[0] * c[1]);
  I[1][2] = I[2][1] = -(in[8] - v * c[1] * c[2]);
  I[0][2] = I[2][0] = -(in[9] - v * c[2] * c[0]);
  mp.centroid = {c[0] + origin[0], c[1] + origin[1], c[2] + origin[2]};
  symmetric_eigen(I, mp.principal_moments, mp.principal_axes);
  return mp;
}

void symmetric_eigen(const Mat3& a_in, Vec3& values, Mat3& vectors) {
  Mat3 a = a_in;
  Mat3 v{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-30 * diag || off == 0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        // Negligible coupling: leave it (an isotropic or axisymmetric tensor keeps the input
        // axes instead of rounding noise picking arbitrary ones).
        if (std::abs(a[p][q]) <= 1e-15 * (std::abs(a[p][p]) + std::abs(a[q][q]))) continue;
        // The rotation that zeroes a[p][q] (Golub & Van Loan, symmetric Schur).
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // a ← a·J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // a ← Jᵀ·a
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int i, int j) { return a[i][i] < a[j][j]; });
  for (int c = 0; c < 3; ++c) {
    values[c] = a[order[c]][order[c]];
    for (int r = 0; r < 3; ++r) vectors[r][c] = v[r][order[c]];
  }
  // A proper rotation: flip the last axis if the frame is left-handed.
  const Vec3 c0{vectors[0][0], vectors[1][0], vectors[2][0]}, c1{vectors[0][1], vectors[1][1], vectors[2][1]},
      c2{vectors[0][2], vectors[1][2], vectors[2][2]};
  if (dot(cross(c0, c1), c2) < 0)
    for (int r = 0; r < 3; ++r) vectors[r][2] = -vectors[r][2];
}

TriangleMesh to_body_frame(const TriangleMesh& mesh, const MassProperties& mp) {
  TriangleMesh out = mesh;
  for (Vec3& v : out.vertices) {
    const Vec3 r = sub(v, mp.centroid);
    for (int c = 0; c < 3; ++c)  // body coordinate c = axis_c · r (axes are the columns)
      v[c] = mp.principal_axes[0][c] * r[0] + mp.principal_axes[1][c] * r[1] + mp.principal_axes[2][c] * r[2];
  }
  return out;
}

double bounding_radius(const TriangleMesh& mesh) {
  double r2 = 0;
  for (const Vec3& v : mesh.vertices) r2 = std::max(r2, dot(v, v));
  return std::sqrt(r2);
}

}  // namespace cascade::geometry
