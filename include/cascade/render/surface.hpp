#pragma once
/// \file The free surface of particle water as a triangle mesh (what the thesis renders for
/// SPH): the kernel-summed number density φ(x) = Σ_j W(|x - x_j|) / Σ_lattice W (1 inside a full
/// lattice, ρ/ρ0 for SPH particles of equal mass), sampled on a grid of half the particle
/// spacing and cut at φ = 1/2 by marching tetrahedra (six per cube: no ambiguous cases, a
/// closed, consistently oriented surface). Written as OBJ for ParaView or Blender.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cascade/render/renderer.hpp"

namespace cascade::render {

struct SurfaceMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< counter-clockwise seen from outside
};

/// The φ = `level` surface of the points (x, y, z) spaced `spacing` apart at rest, with a
/// Wendland C2 kernel of support 3 spacings.
[[nodiscard]] SurfaceMesh particle_surface(std::span<const double> x, std::span<const double> y,
                                           std::span<const double> z, double spacing, double level = 0.5);

/// Wavefront OBJ (v and f lines). Throws cascade::Error naming the file.
void write_obj(const std::string& path, const SurfaceMesh& mesh);

}  // namespace cascade::render
