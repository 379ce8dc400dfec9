#pragma once
/// \file Coarse-grained fields (Goldhirsch 2010, as MercuryCG): particle data smoothed with a
/// Gaussian kernel of width w (cut at 3 w; each particle's weights over the grid's lattice sum
/// to exactly one, so the fields hold the mass) onto the points of a regular grid — density ρ = Σ m φ,
/// velocity V = Σ m v φ / ρ, kinetic stress −Σ m v' ⊗ v' φ (v' = v − V), contact stress
/// Σ_c l_c ⊗ f_c φ(x − x_c) (the branch vector l from the particle to its partner, or to the
/// contact point for a wall or a body, the force f on the particle; deposited at the contact
/// point) — written as VTK image data (.vti). Tension positive, as the particles' stress.

#include <string>
#include <vector>

#include "cascade/io/vtk_format.hpp"

#include "cascade/core/math.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "cascade/io/contact_output.hpp"

namespace cascade {

struct CoarseGrainSettings {
  double cell = 0;   ///< grid spacing [m]; 0: no fields
  double width = 0;  ///< the kernel's standard deviation w [m] (cut at 3 w); 0: the cell
};

/// The fields on the grid over `box` (points every `cell`, x fastest): density [kg/m³],
/// velocity [m/s], kinetic and contact stress [Pa] (row-major 3 × 3).
struct CoarseGrainedFields {
  std::array<std::size_t, 3> dims{};
  Vec3 origin{};
  double spacing = 0;
  std::vector<double> density, velocity, kinetic_stress, contact_stress;
};
/// cascade::Error if the grid would have more than 10^7 points.
[[nodiscard]] CoarseGrainedFields coarse_grain(const DemSystem::State& state, const std::vector<ContactRecord>& contacts,
                                               const Box& box, const CoarseGrainSettings& settings);

/// DIR/fields_NNNNNN.vti; returns its name.
std::string write_fields_vti(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& fields,
                             VtkFormat format = VtkFormat::binary);

}  // namespace cascade
