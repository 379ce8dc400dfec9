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
#include "cascade/dem/halo.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "cascade/io/contact_output.hpp"

namespace cascade {

struct CoarseGrainSettings {
  double cell = 0;   ///< grid spacing [m]; 0: no fields
  double width = 0;  ///< the kernel's standard deviation w [m] (cut at 3 w); 0: the cell
};

/// The fields on the grid over `box` (points every `cell`, x fastest): density [kg/m³],
/// velocity [m/s], kinetic and contact stress [Pa] (row-major 3 × 3) — of the whole grid, or of
/// one piece of it (a process's part): the points `first` … `first + dims − 1`.
struct CoarseGrainedFields {
  std::array<std::size_t, 3> dims{};   ///< the points this holds, per axis
  std::array<std::size_t, 3> first{};  ///< the index of its first point in the whole grid
  std::array<std::size_t, 3> whole{};  ///< the whole grid's points per axis
  Vec3 origin{};                       ///< the whole grid's first point
  double spacing = 0;
  std::vector<double> density, velocity, kinetic_stress, contact_stress;
};
/// cascade::Error if the grid would have more than 10^7 points. `periodic`: the levers across a
/// periodic boundary at their minimum image.
[[nodiscard]] CoarseGrainedFields coarse_grain(const DemSystem::State& state, const std::vector<ContactRecord>& contacts,
                                               const Box& box, const CoarseGrainSettings& settings,
                                               const PeriodicAxes& periodic = {});

/// Under several processes (collective: every process calls it): this process's piece of the
/// grid over `box` — the points in its sub-domain and, along each axis, the first of the next
/// one (pieces share a layer, as ParaView's do) — from its particles and contacts and those of
/// the other processes within the kernel's reach of it (Halo::share_near): `owned`, the
/// system's owned_particles(), and `own_rows`, its local_contact_records(). Every point holds
/// the bits of the whole grid one process computes; an empty piece (a sub-domain between two
/// points) has dims 0. The ghosts' positions and velocities must be their owners' now
/// (DemSystem::refresh_ghosts).
[[nodiscard]] CoarseGrainedFields coarse_grain_piece(const DemSystem& system, Halo& halo, const DemSystem::State& owned,
                                                     const std::vector<ContactRecord>& own_rows, const Box& box,
                                                     const CoarseGrainSettings& settings);

/// DIR/fields_NNNNNN.vti; returns its name.
std::string write_fields_vti(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& fields,
                             VtkFormat format = VtkFormat::binary);
/// Under several processes: each writes its piece (if not empty) as
/// DIR/pieces/fields_NNNNNN_pK.vti; then, once every piece is in place, the first writes
/// DIR/fields_NNNNNN.pvti over `grid`'s lattice naming the pieces (`pieces`: every process's
/// points, in process order; the empty ones left out) and returns its name.
struct GridPiece {
  std::array<std::size_t, 3> first{}, dims{};
};
void write_fields_piece(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& fields, int piece,
                        VtkFormat format = VtkFormat::binary);
std::string write_fields_pvti(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& grid,
                              const std::vector<GridPiece>& pieces, VtkFormat format = VtkFormat::binary);

}  // namespace cascade
