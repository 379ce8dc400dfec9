#pragma once
/// \file Cell-size rules per particle model (seed 000, section 5.1.1): the cell edge must be at
/// least the largest distance at which two particles interact, so that every partner of a
/// particle lies in its own or a neighbouring cell; a larger cell only adds candidates.


namespace cascade::cell_size {

/// DEM spheres: the largest contact distance, 2·r_max, plus the neighbour-list skin.
[[nodiscard]] constexpr double dem(double max_radius, double skin = 0.0) {
  return 2.0 * max_radius + skin;
}

/// Spring-mass soft bodies: particles touch at r_i + r_j, so the seed's "no larger than twice
/// the particle radius" is the smallest correct cell for equal radii.
[[nodiscard]] constexpr double spring_mass(double radius) { return 2.0 * radius; }

/// SPH: the support radius (width) of the smoothing kernel.
[[nodiscard]] constexpr double sph(double kernel_width) { return kernel_width; }

}  // namespace cascade::cell_size
