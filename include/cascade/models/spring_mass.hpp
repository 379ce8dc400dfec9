#pragma once
/// \file Seed 000's modified spring-mass model (the NVIDIA "particles" sample's collideSpheres in
/// physical units): touching particles are pushed apart by Hooke's law on the overlap with rest
/// length r_i + r_j, plus damping on the relative velocity, shear on its tangential part and an
/// attraction along the separation. Water is a set of such particles; soft bodies (a jelly
/// cube) are lattices of them joined by damped springs, colliding through the same grid. The
/// grid cell is 2 r (cell_size::spring_mass). See docs/models.md.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "cascade/core/simd_targets.hpp"
#include "cascade/models/particle_set.hpp"
#include "cascade/models/sorted_neighbors.hpp"
#include "cascade/models/spring_mass_backend.hpp"

namespace cascade::models {

struct SpringMassSettings {
  double dt = 0;
  Vec3 gravity{0, 0, 0};
  ModelDomain domain;
  double radius = 0;          ///< particle radius r [m]
  double density = 1000;      ///< of a particle's sphere [kg/m³]: m = ρ 4/3 π r³
  double spring = 0;          ///< k [N/m] on the overlap (and against walls)
  double damping = 0;         ///< [N s/m] on the relative velocity
  double shear = 0;           ///< [N s/m] on the tangential relative velocity
  double attraction = 0;      ///< [N/m] on the separation while touching
  double bond_stiffness = 0;  ///< soft-body springs [N/m]
  double bond_damping = 0;    ///< soft-body springs, along the bond [N s/m]
  std::vector<Wall> walls;
  bool allow_large_dt = false;
  /// Verlet-list skin [m]: partners within 2 r + skin are listed, and the grid is rebuilt (and
  /// the particles re-sorted) once one has moved skin / 2. 0 chooses 0.4 r.
  double skin = 0;
};

/// A soft-body spring between particles `a` and `b` (ids) with its rest length.
struct Bond {
  std::uint32_t a, b;
  double rest;
};

struct SpringMassStats {
  Energies energy;
  double elastic = 0;  ///< contact, wall, attraction and bond energy
  std::size_t contacts = 0;
  double max_overlap = 0;
};

class SpringMassSystem {
 public:
  /// Validates the settings and the bonds (throws cascade::Error naming the particle or bond).
  /// `solids`: as set_solids, from the first evaluation on.
  SpringMassSystem(SpringMassSettings settings, ParticleSet particles, std::vector<Bond> bonds = {},
                   std::span<const Solid> solids = {});

  /// Where the solids (a World's spheres) are at the end of the coming step (call before
  /// step()): a particle touching one (closer than r + R) is pushed by the particles' law —
  /// Hooke on the overlap, damping and shear on the velocity relative to the ball's surface,
  /// no attraction — and the ball by the opposite force at its surface point. Throws
  /// cascade::Error for a radius that is not positive or a pose that is not finite.
  void set_solids(std::span<const Solid> solids);
  void step();
  /// `steps` calls of step(), on the step backend where one is set.
  void advance(std::uint64_t steps);
  /// Runs advance()'s steps on `backend` (a GPU: docs/gpu.md; nullptr: the CPU's loops again),
  /// with the CPU's bits where it rounds as the host does; the particles go to it at the start
  /// of each call and come back at its end (the sort and the list rebuilt there, the host taking
  /// its order and list then). step() stays on the CPU. cascade::Error with solids (a World:
  /// their contacts are the CPU's).
  void set_step_backend(std::shared_ptr<SpringMassBackend> backend);
  [[nodiscard]] const SpringMassBackend* step_backend() const { return backend_.get(); }
  /// The arrays as the per-element bodies see them (spring_mass_bodies.hpp).
  [[nodiscard]] SpringMassView view();
  /// The particles' force and torque (about the centre) on each solid, from the last evaluation.
  [[nodiscard]] std::span<const Vec3> solid_forces() const { return solid_force_; }
  [[nodiscard]] std::span<const Vec3> solid_torques() const { return solid_torque_; }
  /// Between steps (a staged run): gravity from the next step on.
  void set_gravity(const Vec3& g) { s_.gravity = g; }
  [[nodiscard]] Vec3 gravity_now() const { return s_.gravity; }

  [[nodiscard]] const ParticleSet& particles() const { return p_; }
  [[nodiscard]] const SpringMassSettings& settings() const { return s_; }
  [[nodiscard]] double mass() const { return mass_; }
  [[nodiscard]] std::uint64_t step_count() const { return step_; }
  [[nodiscard]] double time() const { return time_; }
  /// sqrt(m / k) for the stiffest spring; dt may be up to 0.3 of it (as for DEM).
  [[nodiscard]] double critical_time_step() const { return critical_; }
  [[nodiscard]] SpringMassStats stats() const;
  /// Grid and neighbour-list rebuilds so far.
  [[nodiscard]] std::uint64_t rebuilds() const { return neighbors_.rebuilds(); }
  [[nodiscard]] std::size_t memory_bytes() const;

  using State = ModelState;
  [[nodiscard]] State state() const;
  void restore(State state);

 private:
  void evaluate();  // when needed the sort into the grid and the list; then all accelerations
  // The particles' contacts with each other, kGroup at a time, once per SIMD target
  // (src/models/spring_mass_kernels.inl).
  template <simd::Target T>
  void contacts();
  void collide_solids();  // the solids' contacts, after the particles' own (spring_mass_solids.cpp)
  void update_slots();  // slot_of_id_ after a sort
  void build_lane_list();  // the Verlet list regrouped, kGroup particles side by side, after a build
  // d = x_j - x_i with the minimum image on periodic axes.
  void separation(std::size_t i, std::size_t j, double* d) const;

  SpringMassSettings s_;
  ParticleSet p_;
  double mass_ = 0, critical_ = 0;
  std::uint64_t step_ = 0;
  double time_ = 0;
  SortedNeighbors neighbors_;
  // Groups of kGroup slots: group g's entries are [group_begin_[g], group_begin_[g+1]) rows of
  // kGroup partners, one per lane; lane_self_ the slot of each lane. Eight on every SIMD target
  // (simd::Vec8), so that the layout does not depend on which one runs.
  static constexpr std::size_t kGroup = 8;
  AlignedVector<std::uint32_t> group_begin_, lane_index_, lane_self_;
  // Bonds by particle id, both directions (CSR): partner id and rest length.
  std::vector<std::uint32_t> bond_begin_, bond_partner_;
  std::vector<double> bond_rest_;
  std::vector<std::uint32_t> slot_of_id_;
  std::vector<Solid> solids_;
  std::vector<Vec3> solid_force_, solid_torque_;
  std::vector<PlaneWall> plane_walls_;  // s_.walls as the bodies read them
  std::shared_ptr<SpringMassBackend> backend_;
  AlignedVector<double> adopted_[3];  // the backend's list positions, taken by the host (advance)
};

}  // namespace cascade::models
