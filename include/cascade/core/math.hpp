#pragma once
/// \file Three-vectors, quaternions and the few operations every layer needs, defined once. The order of
/// the operations is part of the contract (results are compared bit for bit): dot sums x, y,
/// then z; cross is the textbook component formula; nothing is fused (-ffp-contract=off).

#include <array>
#include <cmath>

namespace cascade {

using Vec3 = std::array<double, 3>;

[[nodiscard]] inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
/// The same on three consecutive doubles (structure-of-arrays code that holds raw pointers).
[[nodiscard]] inline double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
[[nodiscard]] inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
[[nodiscard]] inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
[[nodiscard]] inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
[[nodiscard]] inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
[[nodiscard]] inline Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }

/// A unit quaternion (w, x, y, z): a rotation.
using Quat = std::array<double, 4>;

/// q v q*: the rotation q applied to v (body to world).
[[nodiscard]] inline Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 u{q[1], q[2], q[3]};
  const Vec3 t = mul(cross(u, v), 2.0);
  return add(add(v, mul(t, q[0])), cross(u, t));
}
/// q* v q: the inverse rotation (world to body).
[[nodiscard]] inline Vec3 rotate_back(const Quat& q, const Vec3& v) { return rotate({q[0], -q[1], -q[2], -q[3]}, v); }
/// The rotation a after b (Hamilton product a b).
[[nodiscard]] inline Quat multiply(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

}  // namespace cascade
