#pragma once
/// \file Headless CPU rendering of a run's frames into pictures: shaded spheres and triangle
/// meshes (DEM) with a depth buffer; fire as additive splats coloured by blackbody temperature;
/// water by screen-space fluid rendering (van der Laan et al. 2009: particle depth splats, a
/// bilateral smoothing of the depth, normals from it, thickness for Beer–Lambert absorption,
/// Fresnel reflection of the sky). See docs/rendering.md.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cascade/core/math.hpp"

namespace cascade::render {

using cascade::Vec3;

struct Camera {
  Vec3 eye{0, -3, 1};
  Vec3 target{0, 0, 0};
  Vec3 up{0, 0, 1};
  double fov_degrees = 40;  ///< vertical field of view
};

/// A camera that sees the whole box [lo, hi] from the front, a little from above and the side.
[[nodiscard]] Camera fit_camera(const Vec3& lo, const Vec3& hi, double aspect);

/// Linear RGB, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgb;  ///< 3 floats per pixel
  [[nodiscard]] std::array<float, 3> at(int x, int y) const {
    const std::size_t k = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x));
    return {rgb[k], rgb[k + 1], rgb[k + 2]};
  }
};

enum class Style { kSpheres, kMesh, kFire, kWater };

/// What to draw: points with radii (spheres, splats), a scalar per point (fire: temperature [K];
/// spheres: a colour index such as the material), and triangles (meshes; with kSpheres both are
/// drawn, nearer hiding farther).
struct Drawable {
  std::span<const double> x, y, z;
  std::span<const double> radius;          ///< per point; empty: `uniform_radius`
  double uniform_radius = 0.01;
  std::span<const double> scalar;          ///< fire: temperature; spheres: colour index
  std::span<const Vec3> vertices;          ///< meshes
  std::span<const std::array<std::uint32_t, 3>> triangles;
  /// kSpheres with triangles too (spheres with mesh bodies): the triangles' colour index; the
  /// kMesh style colours them by `scalar`.
  std::span<const double> triangle_scalar;
  /// Spheres coloured by a continuous field instead (`value`, one per point, through a
  /// blue–green–yellow map from `value_min` to `value_max`), with a colour bar at the right.
  std::span<const double> value;
  double value_min = 0, value_max = 1;
  /// Per triangle: drawn see-through (walls: 0.35 opacity over what is behind them) when set.
  std::span<const double> triangle_translucent;
};

/// The colour map of continuous fields: t in [0, 1] from dark blue through green to yellow.
[[nodiscard]] std::array<double, 3> colour_map(double t);

/// Renders on all threads (rows are split between the workers; the picture does not depend on
/// the thread count).
[[nodiscard]] Image render(const Drawable& d, Style style, const Camera& camera, int width, int height);

/// 8-bit sRGB PNG (zlib). Throws cascade::Error naming the file when it cannot be written.
void write_png(const std::string& path, const Image& image);

/// The colour of a black body at temperature T [K] (Planck's law over the CIE matching
/// functions' analytic fit, normalised to 1 at its maximum channel), for fire.
[[nodiscard]] std::array<double, 3> blackbody(double temperature);

}  // namespace cascade::render
