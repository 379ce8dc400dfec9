#pragma once
/// \file What the particle models of seed 000 share: positions, velocities and accelerations in
/// structure-of-arrays form with stable ids; the sort into grid order that starts every step
/// (calcHash → sort → reorder of the NVIDIA particles sample, through the one UniformGrid); and
/// the kick–drift update that checks every particle. See docs/models.md.

#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/math.hpp"
#include "cascade/core/wall.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "cascade/models/model_bodies.hpp"

namespace cascade {

}  // namespace cascade

namespace cascade::models {

/// Particles of one model. Index = storage slot, re-sorted into grid order every step; `id` is
/// the particle's stable identity (scene order, or emission order).
struct ParticleSet {
  AlignedVector<double> x, y, z, vx, vy, vz;
  AlignedVector<double> ax, ay, az;  ///< acceleration of the last evaluation
  std::vector<std::uint32_t> id;
  [[nodiscard]] std::size_t size() const { return x.size(); }
  void add(std::uint32_t id, const Vec3& position, const Vec3& velocity);
  [[nodiscard]] std::size_t memory_bytes() const;
  /// Throws cascade::Error when a position, velocity or acceleration is not finite (a state
  /// read back from a file: the grid cannot place a NaN).
  void check_finite(const char* what) const;
};

/// The space a model's particles live in: leaving a non-periodic axis is an error.
struct ModelDomain {
  Box box;
  std::array<bool, 3> periodic{false, false, false};
  double max_speed = 1e3;  ///< [m/s]; faster counts as a blow-up
};

/// Sorts a particle set into grid order: builds the grid on the positions, then permutes every
/// array (and the caller's `extra` per-particle arrays) so that slot k of the grid is storage
/// index k — neighbours then sit next to each other in memory. Allocates nothing once warm.
class GridSorter {
 public:
  void sort(ParticleSet& p, UniformGrid& grid, const GridSpec& spec,
            std::initializer_list<AlignedVector<double>*> extra = {});
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  void permute(const UniformGrid& grid, AlignedVector<double>& a);
  AlignedVector<double> scratch_;
  std::vector<std::uint32_t> ids_;
};

/// Symplectic Euler, as the NVIDIA sample integrates: v += a·dt, x += v·dt, periodic axes
/// wrapped. Throws cascade::Error naming the particle id and `step` if a particle leaves the
/// domain, is not finite or moves faster than the domain's max_speed.
void kick_drift(ParticleSet& p, double dt, const ModelDomain& domain, std::uint64_t step);
/// kick_drift()'s pieces, for a loop elsewhere (a step backend): the arrays and constants its
/// per-particle body (model_bodies.hpp) reads, and its error for the first wrong slot (`bad`;
/// nothing when bad >= p.size()).
[[nodiscard]] inline ParticleArrays particle_arrays(ParticleSet& p) {
  return {p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(), p.ax.data(), p.ay.data(), p.az.data()};
}
[[nodiscard]] KickDriftConstants kick_drift_constants(double dt, const ModelDomain& domain);
void throw_if_wrong(const ParticleSet& p, const ModelDomain& domain, std::uint64_t step, std::size_t bad);

/// Kinetic and gravitational potential energy of particles of equal mass.
struct Energies {
  double kinetic = 0, potential = 0;
};
[[nodiscard]] Energies energies(const ParticleSet& p, double mass, const Vec3& gravity);

/// The grid spec every model uses: the cell edge, the domain when all axes are bounded or some
/// are periodic (otherwise the particles' bounding box), periodic axes.
[[nodiscard]] GridSpec model_grid_spec(double cell, const ModelDomain& domain);

/// A ball that moves through a model's particles (a sphere of a World, docs/world.md): SPH
/// samples it by boundary particles that move with it, spring-mass particles collide with it;
/// either gives the force and torque (about its centre) its particles exert on it.
struct Solid {
  Vec3 centre{0, 0, 0}, velocity{0, 0, 0}, spin{0, 0, 0};
  Vec3 acceleration{0, 0, 0};  ///< of its centre (SPH's pressure extrapolation)
  double radius = 0;
};

/// Throws cascade::Error naming the solid (its place, `where` it is: "in the fire") when a pose
/// is not finite or a radius not positive: what every model's set_solids checks first.
void check_solids(std::span<const Solid> solids, const char* where);

/// The dynamic state of a model (checkpoints): restoring it continues the run bit for bit.
struct ModelState {
  ParticleSet particles;
  std::uint64_t step = 0;
  double time = 0;
  /// Positions at the last neighbour-list build (models with a Verlet list; else empty): the
  /// list decides the order of the force sums, so a restored run rebuilds it from these.
  AlignedVector<double> x0, y0, z0;
};

}  // namespace cascade::models
