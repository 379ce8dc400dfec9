#pragma once
/// \file Closed triangle meshes: the shapes of non-spherical particles and of mesh walls.
/// A mesh is checked once (closed, consistently oriented outwards, no degenerate triangle),
/// then its mass properties come from the divergence theorem.

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "cascade/core/math.hpp"

namespace cascade::geometry {

using cascade::Vec3;
using Mat3 = std::array<std::array<double, 3>, 3>;  ///< row-major

/// Vertices and triangles (indices into the vertices, counter-clockwise seen from outside).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

/// Throws cascade::Error naming `name` and the offending triangle when the mesh is empty, has
/// an index out of range or a vertex that is not finite: what every mesh must pass (walls too).
void validate_mesh(const TriangleMesh& mesh, std::string_view name);

/// Throws cascade::Error naming `name` and the offending triangle when the mesh is empty, has
/// an index out of range, a degenerate triangle (area ≤ 1e-12 of the largest), an edge not
/// shared by exactly two triangles (not closed), two neighbours of opposite orientation, or
/// encloses a negative volume (inside out).
void validate_closed_mesh(const TriangleMesh& mesh, std::string_view name);

/// Mass properties for unit density (multiply mass and inertia by the density).
struct MassProperties {
  double volume = 0;
  Vec3 centroid{};
  Mat3 inertia{};            ///< about the centroid, world axes
  Vec3 principal_moments{};  ///< eigenvalues of `inertia`, ascending
  Mat3 principal_axes{};     ///< columns: the unit eigenvectors (a proper rotation, det +1)
};

/// Volume, centroid and inertia of the solid a closed mesh bounds (Mirtich 1996 / Eberly's
/// formulation of the divergence theorem over the triangles), then its principal axes.
[[nodiscard]] MassProperties mass_properties(const TriangleMesh& mesh);

/// Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations: eigenvalues
/// ascending and the matching unit eigenvectors as columns (a proper rotation).
void symmetric_eigen(const Mat3& a, Vec3& values, Mat3& vectors);

/// The mesh moved so that its centroid is the origin and its principal axes are x, y, z
/// (the body frame of a rigid particle); `mp` must be mass_properties(mesh).
[[nodiscard]] TriangleMesh to_body_frame(const TriangleMesh& mesh, const MassProperties& mp);

/// Largest distance of a vertex from the origin.
[[nodiscard]] double bounding_radius(const TriangleMesh& mesh);

}  // namespace cascade::geometry
