// The triangle-distance kernels (triangle_kernels.hpp says what they are), included without a
// guard into the namespace of each lane world: `cascade` for the compile-time target
// (triangle_kernels.hpp), `cascade::simd_<target>` for the batches dispatched at run time
// (src/narrowphase/triangle_distance.cpp); `simd::` is that world's lane vocabulary.
// The helpers are always inlined into `exact` and `penalty`: left to itself GCC kept the
// face tests out of line in the AVX2 world, the best candidate passing through memory
// (docs/benchmarks.md, "The triangle kernels inlined"). The kernels themselves stay calls.

namespace narrowphase {
namespace kernel {


using simd::fmadd;
using simd::fmsub;
using simd::select;
using simd::vmax;
using simd::vmin;

template <class V>
struct V3 {
  V x, y, z;
};
template <class V>
[[gnu::always_inline]] inline V3<V> operator+(const V3<V>& a, const V3<V>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class V>
[[gnu::always_inline]] inline V3<V> operator-(const V3<V>& a, const V3<V>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class V>
[[gnu::always_inline]] inline V3<V> operator*(const V3<V>& a, const V& s) { return {a.x * s, a.y * s, a.z * s}; }
/// p + d·s, fused.
template <class V>
[[gnu::always_inline]] inline V3<V> axpy(const V3<V>& p, const V3<V>& d, const V& s) {
  return {fmadd(d.x, s, p.x), fmadd(d.y, s, p.y), fmadd(d.z, s, p.z)};
}
template <class V>
[[gnu::always_inline]] inline V dot(const V3<V>& a, const V3<V>& b) { return fmadd(a.x, b.x, fmadd(a.y, b.y, a.z * b.z)); }
template <class V>
[[gnu::always_inline]] inline V3<V> cross(const V3<V>& a, const V3<V>& b) {
  return {fmsub(a.y, b.z, a.z * b.y), fmsub(a.z, b.x, a.x * b.z), fmsub(a.x, b.y, a.y * b.x)};
}
template <class M, class V>
[[gnu::always_inline]] inline V3<V> select3(const M& m, const V3<V>& a, const V3<V>& b) {
  return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}
template <class V>
[[gnu::always_inline]] inline V clamp01(const V& s) { return vmin(vmax(s, V(0.0)), V(1.0)); }

/// A triangle: its three vertices.
template <class V>
struct Tri {
  V3<V> v[3];
};

/// The answer for one pair: squared distance, the closest point p on the first triangle and q
/// on the second; `touching` when the triangles intersect or touch (distance exactly 0).
template <class V>
struct Closest {
  V d2;
  V3<V> p, q;
  simd::mask_t<V> touching;
};

/// Keeps the candidate (d2, p, q) if it is strictly closer than the best so far.
template <class V>
[[gnu::always_inline]] inline void keep_closer(Closest<V>& best, const V& d2, const V3<V>& p, const V3<V>& q) {
  const auto closer = d2 < best.d2;
  best.d2 = select(closer, d2, best.d2);
  best.p = select3(closer, p, best.p);
  best.q = select3(closer, q, best.q);
}

/// An edge P + s·d, s ∈ [0, 1], with |d|² and its inverse (0 for a degenerate edge).
template <class V>
struct Edge {
  V3<V> P, d;
  V len2, inv_len2;
};

template <class V>
[[gnu::always_inline]] inline Edge<V> make_edge(const V3<V>& P, const V3<V>& d, const V& tiny) {
  const V len2 = dot(d, d);
  return {P, d, len2, select(len2 > tiny, V(1.0) / len2, V(0.0))};
}

/// Closest points of two edges (Ericson, Real-Time Collision Detection, 5.1.9, made
/// branch-free: s is always re-derived from the clamped t, which gives Ericson's answer in
/// every case). Degenerate edges (length² ≤ tiny) and parallel ones (sin² of the angle
/// ≤ 1e-14) take s = 0 first, which stays exact for them.
template <class V>
[[gnu::always_inline]] inline void segment_segment(Closest<V>& best, const Edge<V>& e1, const Edge<V>& e2) {
  const V3<V> r = e1.P - e2.P;
  const V a = e1.len2, e = e2.len2, b = dot(e1.d, e2.d);
  const V c = dot(e1.d, r), f = dot(e2.d, r);
  const V denom = fmsub(a, e, b * b);
  const auto skew = denom > V(1e-14) * a * e;
  const V s0 = select(skew, clamp01(fmsub(b, f, c * e) / select(skew, denom, V(1.0))), V(0.0));
  const V t = clamp01(fmadd(b, s0, f) * e2.inv_len2);
  const V s = clamp01(fmsub(b, t, c) * e1.inv_len2);
  const V3<V> p = axpy(e1.P, e1.d, s), q = axpy(e2.P, e2.d, t);
  const V3<V> w = p - q;
  keep_closer(best, dot(w, w), p, q);
}

/// Per-triangle data the vertex–face and crossing tests share: normal n, 1/|n|² (0 for a
/// degenerate triangle), the in-plane inward edge normals n × e_k and their offsets, so that
/// the edge function w_k(X) = (X − v0)·(n × e_k) − offset_k is ≥ 0 for X inside (boundary
/// included) on every edge k.
template <class V>
struct Face {
  V3<V> n;
  V inv_n2;
  V3<V> inward[3];
  V offset[3];
  simd::mask_t<V> valid;
};

template <class V>
[[gnu::always_inline]] inline Face<V> make_face(const Tri<V>& t, const V3<V> e[3], const V& tiny2) {
  Face<V> f;
  f.n = cross(e[0], t.v[2] - t.v[0]);
  const V n2 = dot(f.n, f.n);
  f.valid = n2 > tiny2;
  f.inv_n2 = select(f.valid, V(1.0) / n2, V(0.0));
  for (int k = 0; k < 3; ++k) f.inward[k] = cross(f.n, e[k]);
  f.offset[0] = V(0.0);
  f.offset[1] = dot(e[0], f.inward[1]);            // (v1 − v0)·inward_1
  f.offset[2] = dot(t.v[2] - t.v[0], f.inward[2]);  // (v2 − v0)·inward_2
  return f;
}

/// The vertices of `other` against the face of `t` (projection inside the face), and the
/// edges of `other` that cross t's face (then the triangles intersect: distance 0).
/// The edge functions are affine and n ⊥ inward_k, so a vertex's projection has the vertex's
/// own values and a crossing point interpolates its edge's end values: one set of dot
/// products serves both tests. `t_is_first` orders the closest points (p, q).
template <class V>
[[gnu::always_inline]] inline void vertices_and_edges_against_face(Closest<V>& best, const Tri<V>& t, const Face<V>& f,
                                            const Tri<V>& other, const V3<V> other_e[3],
                                            bool t_is_first) {
  V sd[3];     // signed distance of each vertex of `other` times |n|
  V w[3][3];   // w[k][m]: edge function m at vertex k
  for (int k = 0; k < 3; ++k) {
    const V3<V>& P = other.v[k];
    const V3<V> rel = P - t.v[0];
    sd[k] = dot(f.n, rel);
    for (int m = 0; m < 3; ++m) w[k][m] = dot(rel, f.inward[m]) - f.offset[m];
    const auto in = (w[k][0] >= V(0.0)) & (w[k][1] >= V(0.0)) & (w[k][2] >= V(0.0)) & f.valid;
    const V h = sd[k] * f.inv_n2;
    const V3<V> proj = axpy(P, f.n, -h);
    const V d2 = select(in, sd[k] * h, V(INFINITY));
    if (t_is_first) keep_closer(best, d2, proj, P);
    else keep_closer(best, d2, P, proj);
  }
  for (int k = 0; k < 3; ++k) {
    const int l = (k + 1) % 3;
    const V s0 = sd[k], s1 = sd[l];
    const auto straddles = ((s0 <= V(0.0)) & (s1 >= V(0.0))) | ((s0 >= V(0.0)) & (s1 <= V(0.0)));
    const auto crosses_plane = straddles & (s0 != s1) & f.valid;
    const V u = s0 / select(crosses_plane, s0 - s1, V(1.0));
    auto in = crosses_plane;
    for (int m = 0; m < 3; ++m) in = in & (fmadd(u, w[l][m] - w[k][m], w[k][m]) >= V(0.0));
    const V3<V> X = axpy(other.v[k], other_e[k], u);
    best.touching = best.touching | in;
    keep_closer(best, select(in, V(0.0), V(INFINITY)), X, X);
  }
}

/// Exact distance: the 9 edge–edge distances, the 6 vertex–face projections and the 6
/// edge–face crossings (the last make intersecting pairs give 0, which the first two alone do
/// not: a triangle can pierce another's interior with all edges and vertices away from it).
/// For disjoint triangles the closest pair is always edge–edge or vertex–face, so the minimum
/// over these candidates is the distance.
template <class V>
inline Closest<V> exact(const Tri<V>& A, const Tri<V>& B) {
  const V3<V> ea[3] = {A.v[1] - A.v[0], A.v[2] - A.v[1], A.v[0] - A.v[2]};
  const V3<V> eb[3] = {B.v[1] - B.v[0], B.v[2] - B.v[1], B.v[0] - B.v[2]};
  V scale2 = dot(ea[0], ea[0]);
  for (int k = 1; k < 3; ++k) scale2 = vmax(scale2, dot(ea[k], ea[k]));
  for (int k = 0; k < 3; ++k) scale2 = vmax(scale2, dot(eb[k], eb[k]));
  const V tiny = scale2 * V(1e-30);
  const V tiny2 = scale2 * scale2 * V(1e-28);

  Closest<V> best{V(INFINITY), A.v[0], B.v[0], simd::mask_t<V>{}};
  best.touching = best.d2 < V(0.0);  // all false
  Edge<V> edges_a[3], edges_b[3];
  for (int k = 0; k < 3; ++k) {
    edges_a[k] = make_edge(A.v[k], ea[k], tiny);
    edges_b[k] = make_edge(B.v[k], eb[k], tiny);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) segment_segment(best, edges_a[i], edges_b[j]);
  const Face<V> fa = make_face(A, ea, tiny2), fb = make_face(B, eb, tiny2);
  vertices_and_edges_against_face(best, A, fa, B, eb, true);
  vertices_and_edges_against_face(best, B, fb, A, ea, false);
  best.touching = best.touching | (best.d2 == V(0.0));
  return best;
}

/// Squared distance from point P to triangle t, branch-free: the face when the projection is
/// inside, else the nearest edge (degenerate triangles: their edges).
template <class V>
[[gnu::always_inline]] inline V point_triangle_d2(const V3<V>& P, const Tri<V>& t) {
  V best(INFINITY);
  for (int k = 0; k < 3; ++k) {
    const V3<V> d = t.v[(k + 1) % 3] - t.v[k], w = P - t.v[k];
    const V len2 = dot(d, d);
    const V s = clamp01(dot(w, d) * select(len2 > V(0.0), V(1.0) / len2, V(0.0)));
    const V3<V> r = w - d * s;
    best = vmin(best, dot(r, r));
  }
  const V3<V> n = cross(t.v[1] - t.v[0], t.v[2] - t.v[0]);
  const V n2 = dot(n, n);
  const V3<V> rel = P - t.v[0];
  const V h = dot(n, rel);
  // Inside when P lies on the inner side of the three edge planes.
  const auto in = (dot(cross(t.v[1] - t.v[0], rel), n) >= V(0.0)) & (dot(cross(t.v[2] - t.v[1], P - t.v[1]), n) >= V(0.0)) &
                  (dot(cross(t.v[0] - t.v[2], P - t.v[2]), n) >= V(0.0)) & (n2 > V(0.0));
  return select(in, vmin(best, h * h / select(n2 > V(0.0), n2, V(1.0))), best);
}

/// Result of the penalty method: the closest points it found (feasible: on the triangles), a
/// certified lower bound on the true squared distance, and whether the two agree to the
/// tolerance (`converged`). The bound makes failure detectable: for any feasible pair (x, y)
/// with n = x − y, the separation of the triangles along n, (min n·A_k − max n·B_k)/|n|, is a
/// lower bound of the distance (weak duality), equal to it at the optimum.
template <class V>
struct PenaltyResult {
  Closest<V> closest;
  simd::mask_t<V> converged;
};

/// The seed's penalty method: minimise ½|x(a,b) − y(c,d)|² + ½ρ Σ max(0, g_i)² over the four
/// barycentric parameters (g: −a, −b, a + b − 1, and the same for c, d) by Newton steps on the
/// 4×4 system (exact Hessian of the piecewise quadratic, a fixed regularisation 1e-6·scale
/// for parallel triangles: never grown, unlike delta's δ·1e4 per step that freezes the
/// iteration). Start at the centroids. Then the parameters are made feasible and certified.
template <class V>
[[gnu::always_inline]] inline PenaltyResult<V> penalty(const Tri<V>& A, const Tri<V>& B, const ::cascade::narrowphase::kernel::PenaltyParameters& prm) {
  const V3<V> j0 = A.v[1] - A.v[0], j1 = A.v[2] - A.v[0];
  const V3<V> mf1 = B.v[1] - B.v[0], mf2 = B.v[2] - B.v[0];
  const V3<V> j2 = V3<V>{V(0.0), V(0.0), V(0.0)} - mf1, j3 = V3<V>{V(0.0), V(0.0), V(0.0)} - mf2;
  const V3<V> r0 = A.v[0] - B.v[0];
  // G = JᵀJ (symmetric) and g = Jᵀ r0: r(u) = r0 + J u, ∇½|r|² = g + G u.
  const V g00 = dot(j0, j0), g01 = dot(j0, j1), g02 = dot(j0, j2), g03 = dot(j0, j3);
  const V g11 = dot(j1, j1), g12 = dot(j1, j2), g13 = dot(j1, j3);
  const V g22 = dot(j2, j2), g23 = dot(j2, j3), g33 = dot(j3, j3);
  const V q0 = dot(j0, r0), q1 = dot(j1, r0), q2 = dot(j2, r0), q3 = dot(j3, r0);
  const V scale = (g00 + g11 + g22 + g33) * V(0.25);
  const V rho = scale * V(prm.penalty);
  const V reg = scale * V(prm.regularisation);

  V u0(1.0 / 3.0), u1(1.0 / 3.0), u2(1.0 / 3.0), u3(1.0 / 3.0);
  const V zero(0.0);
  for (int it = 0; it < prm.iterations; ++it) {
    // Violations of the constraints (positive where violated) and the active sets.
    const V va = vmax(-u0, zero), vb = vmax(-u1, zero), vab = vmax(u0 + u1 - V(1.0), zero);
    const V vc = vmax(-u2, zero), vd = vmax(-u3, zero), vcd = vmax(u2 + u3 - V(1.0), zero);
    const V aa = select(u0 < zero, rho, zero), ab = select(u1 < zero, rho, zero);
    const V aab = select(u0 + u1 > V(1.0), rho, zero);
    const V ac = select(u2 < zero, rho, zero), ad = select(u3 < zero, rho, zero);
    const V acd = select(u2 + u3 > V(1.0), rho, zero);
    // Gradient of the penalised objective.
    const V r0g = q0 + g00 * u0 + g01 * u1 + g02 * u2 + g03 * u3 + rho * (vab - va);
    const V r1g = q1 + g01 * u0 + g11 * u1 + g12 * u2 + g13 * u3 + rho * (vab - vb);
    const V r2g = q2 + g02 * u0 + g12 * u1 + g22 * u2 + g23 * u3 + rho * (vcd - vc);
    const V r3g = q3 + g03 * u0 + g13 * u1 + g23 * u2 + g33 * u3 + rho * (vcd - vd);
    // Hessian H = G + penalty terms + reg·I; solve H·du = grad by LDLᵀ.
    const V h00 = g00 + aa + aab + reg, h11 = g11 + ab + aab + reg, h01 = g01 + aab;
    const V h22 = g22 + ac + acd + reg, h33 = g33 + ad + acd + reg, h23 = g23 + acd;
    const V d0 = h00, id0 = V(1.0) / d0;
    const V l10 = h01 * id0, l20 = g02 * id0, l30 = g03 * id0;
    const V d1 = h11 - l10 * l10 * d0, id1 = V(1.0) / d1;
    const V l21 = (g12 - l20 * l10 * d0) * id1, l31 = (g13 - l30 * l10 * d0) * id1;
    const V d2 = h22 - l20 * l20 * d0 - l21 * l21 * d1, id2 = V(1.0) / d2;
    const V l32 = (h23 - l30 * l20 * d0 - l31 * l21 * d1) * id2;
    const V d3 = h33 - l30 * l30 * d0 - l31 * l31 * d1 - l32 * l32 * d2, id3 = V(1.0) / d3;
    const V y0 = r0g, y1 = r1g - l10 * y0, y2 = r2g - l20 * y0 - l21 * y1;
    const V y3 = r3g - l30 * y0 - l31 * y1 - l32 * y2;
    const V x3 = y3 * id3, x2 = y2 * id2 - l32 * x3, x1 = y1 * id1 - l21 * x2 - l31 * x3;
    const V x0 = y0 * id0 - l10 * x1 - l20 * x2 - l30 * x3;
    u0 = u0 - x0;
    u1 = u1 - x1;
    u2 = u2 - x2;
    u3 = u3 - x3;
  }
  // A singular system (rounding in a degenerate pair) leaves NaN: restart from the centroid,
  // which is feasible, so the answer stays an upper bound and the certificate fails.
  for (V* u : {&u0, &u1, &u2, &u3}) *u = select(*u == *u, *u, V(1.0 / 3.0));
  // Feasible parameters: clip to the barycentric triangle (a, b ≥ 0, a + b ≤ 1).
  const auto feasible = [&](V& a, V& b) {
    a = vmax(a, zero);
    b = vmax(b, zero);
    const V s = a + b;
    const V inv = select(s > V(1.0), V(1.0) / s, V(1.0));
    a = a * inv;
    b = b * inv;
  };
  feasible(u0, u1);
  feasible(u2, u3);
  PenaltyResult<V> out;
  out.closest.p = axpy(axpy(A.v[0], j0, u0), j1, u1);
  out.closest.q = axpy(axpy(B.v[0], mf1, u2), mf2, u3);
  const V3<V> n = out.closest.p - out.closest.q;
  const V nn = dot(n, n);
  out.closest.d2 = nn;
  // Certificate: nn − lower ≤ gap·nn, where lower = |n|·(lower bound of the distance).
  V min_a = dot(n, A.v[0]), max_b = dot(n, B.v[0]);
  for (int k = 1; k < 3; ++k) {
    min_a = vmin(min_a, dot(n, A.v[k]));
    max_b = vmax(max_b, dot(n, B.v[k]));
  }
  const V lower = min_a - max_b;
  const V size2 = vmax(vmax(g00, g11), vmax(g22, g33));
  const auto touching = nn <= size2 * V(prm.touching * prm.touching);
  out.converged = (nn - lower <= V(prm.relative_gap) * nn) | touching;
  out.closest.touching = touching;
  return out;
}

}  // namespace kernel
}  // namespace narrowphase
