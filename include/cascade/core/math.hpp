#pragma once
/// \file Three-vectors and the few operations every layer needs, defined once. The order of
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

}  // namespace cascade
