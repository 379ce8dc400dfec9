#pragma once
/// \file A world of particle groups with one clock: spheres (DemSystem) and triangulated rigid
/// bodies and mesh walls (MeshSystem), coupled by sphere–body contacts. Each group keeps its
/// own interactions (sphere pairs and plane walls; body pairs); the coupling runs between the
/// groups' two half steps, so that every force of a step sees the same positions. A world
/// with only one group is never built: such a scene runs its system alone, exactly as before.
/// docs/world.md.

#include <vector>

#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/dem/sphere_body_contacts.hpp"
#include "cascade/models/fire.hpp"
#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"
#include "cascade/models/vortex.hpp"

namespace cascade {

/// An SPH fluid in a world: every sphere is a solid in it (models::Solid), pushed by the
/// fluid's pressure and viscosity and pushing back. Its dt, gravity and domain must be the
/// spheres'.
struct FluidDef {
  models::SphSettings settings;
  models::ParticleSet particles;
};

/// Spring-mass water (and soft bodies, bonded lattices of its particles) in a world: its
/// particles collide with the spheres by their own law (models::SpringMassSystem::set_solids).
/// Its dt, gravity and domain must be the spheres'.
struct SpringMassDef {
  models::SpringMassSettings settings;
  models::ParticleSet particles;
  std::vector<models::Bond> bonds;
};

/// Vortons in a world: the vortex model's settings (its passive fire included) and vortons. Its
/// dt and gravity must be the spheres'.
struct VortexDef {
  models::VortexSettings settings;
  models::Vortons vortons;
};

/// What a world is made of: the spheres' settings and particles, the bodies' settings, shapes
/// and bodies, and a fluid (SPH or spring-mass, not both). The settings must share dt, gravity
/// and materials (the scene reader fills them from one scene).
struct WorldDef {
  DemSettings spheres;
  Particles particles;
  MeshSettings bodies;
  std::vector<MeshShape> shapes;
  RigidBodies rigid_bodies;
  std::optional<FluidDef> fluid;
  std::optional<SpringMassDef> spring_mass;
  /// Fire (seed 000's non-interacting particles, with its emitters), kept out of the spheres:
  /// smoke flows round them (models::FireSystem::set_solids). Beside a fluid or alone.
  std::optional<models::FireSettings> fire;
  /// Vortons (seed 000's vortex model, with its passive particles): each sphere turns their flow
  /// round it as a dipole of potential flow does (models::VortexSystem::set_solids).
  std::optional<VortexDef> vortex;
};

class World {
 public:
  /// Validates both groups (errors name the particle or body) and computes every force.
  explicit World(WorldDef def);

  /// One step of every group: velocity Verlet with the coupling forces between the halves.
  void step();
  void advance(std::uint64_t steps) {
    for (std::uint64_t s = 0; s < steps; ++s) step();
  }

  [[nodiscard]] const DemSystem& spheres() const { return spheres_; }
  /// Between steps: spheres entering and leaving (dem/particle_flow.hpp; DemSystem::add_particles).
  void add_spheres(const Particles& added) { spheres_.add_particles(added); }
  void remove_spheres(std::span<const std::uint32_t> ids) { spheres_.remove_particles(ids); }
  /// Between steps: spheres' velocities (DemSystem::set_velocities).
  void set_sphere_velocities(std::span<const std::uint32_t> ids, std::span<const double> v) {
    spheres_.set_velocities(ids, v);
  }
  /// Between steps: spheres placed elsewhere (DemSystem::set_positions); their contacts with
  /// the bodies are forgotten too.
  void set_sphere_positions(std::span<const std::uint32_t> ids, std::span<const double> x) {
    spheres_.set_positions(ids, x);
    coupling_.forget(ids);
  }
  void retain_replaced_sphere_storage(bool on) { spheres_.retain_replaced_storage(on); }
  /// Staged runs, between steps: gravity, a plane wall out or back (for both groups), a mesh
  /// wall out or back, a material's friction and restitution (both groups share the list).
  void set_gravity(const Vec3& g) {
    spheres_.set_gravity(g), bodies_.set_gravity(g);
    if (fluid_) fluid_->set_gravity(g);
    if (fire_) fire_->set_gravity(g);
    if (vortex_) vortex_->set_gravity(g);
    if (spring_mass_) spring_mass_->set_gravity(g);
  }
  void set_plane_active(std::size_t wall, bool active) {
    spheres_.set_wall_active(wall, active), bodies_.set_plane_active(wall, active);
  }
  void set_body_active(std::size_t body, bool active) { bodies_.set_active(body, active); }
  void set_material(std::size_t index, const Material& m) { spheres_.set_material(index, m), bodies_.set_material(index, m); }
  [[nodiscard]] const MeshSystem& bodies() const { return bodies_; }
  [[nodiscard]] const SphereBodyContacts& coupling() const { return coupling_; }
  /// The SPH fluid, the spring-mass particles, or nullptr.
  [[nodiscard]] const models::SphSystem* fluid() const { return fluid_.get(); }
  [[nodiscard]] const models::SpringMassSystem* spring_mass() const { return spring_mass_.get(); }
  [[nodiscard]] const models::FireSystem* fire() const { return fire_.get(); }
  [[nodiscard]] const models::VortexSystem* vortex() const { return vortex_.get(); }
  /// The particles of whichever of the two the world has, or nullptr.
  [[nodiscard]] const models::ParticleSet* fluid_particles() const {
    return fluid_ ? &fluid_->particles() : spring_mass_ ? &spring_mass_->particles() : nullptr;
  }
  [[nodiscard]] std::uint64_t step_count() const { return spheres_.step_count(); }
  [[nodiscard]] double time() const { return spheres_.time(); }
  /// The smaller of the groups' critical time steps (a group without moving members has none).
  [[nodiscard]] double critical_time_step() const;
  /// Energies and contacts of both groups and their coupling, summed (max_overlap: the largest;
  /// dissipated: the spheres' contacts and the sphere–body contacts, with the energy ledger).
  [[nodiscard]] DemStats stats() const;
  /// With the energy ledger (the spheres' settings): the work body i's prescribed motion has
  /// done on what touches it since the run began [J] — the power −(F·v + T·ω), and a belt's
  /// Σ F·u (SphereBodyContacts::surface_power), summed over the steps by the trapezoid rule; 0
  /// for a body that is not a wall, and without the ledger.
  [[nodiscard]] double wall_work(std::size_t body) const { return body < wall_work_.size() ? wall_work_[body] : 0.0; }

  /// Everything a restart needs: restoring it continues the run bit for bit.
  struct State {
    std::uint64_t step = 0;  ///< the groups' (equal) step
    DemSystem::State spheres;
    MeshSystem::State bodies;
    std::vector<SphereBodyContacts::Contact> contacts;
    double coupling_dissipated = 0;  ///< the sphere–body contacts' part of the ledger
    std::vector<double> wall_work;   ///< per body (wall_work), with the ledger
    std::vector<double> wall_power;  ///< per body, the power at this step (the next trapezoid's start)
    /// With a fluid (SPH or spring-mass): its state, and the spheres as it saw them at its last
    /// evaluation (in id order: the half-step velocities and the accelerations it used).
    std::optional<models::ModelState> fluid;
    std::vector<models::Solid> solids;
    std::optional<models::FireSystem::State> fire;  ///< with fire
    std::optional<models::VortexSystem::State> vortex;  ///< with vortons
  };
  [[nodiscard]] State state() const;
  /// Throws cascade::Error if the state does not fit this world.
  void restore(State state);

 private:
  World(WorldDef&& def, int);  // after the checks
  DemSystem spheres_;
  MeshSystem bodies_;
  SphereBodyContacts coupling_;
  // The ledger's wall work: per body, the work so far and the power at the last step.
  std::vector<double> wall_work_, wall_power_;
  void start_ledger();  // wall_power_ from the current forces
  // The fluid and the spheres as its solids: slots in id order (renewed when the spheres'
  // storage order changes), their velocities before the step, and the solids of the last step.
  std::unique_ptr<models::SphSystem> fluid_;
  std::unique_ptr<models::SpringMassSystem> spring_mass_;
  std::unique_ptr<models::FireSystem> fire_;
  std::unique_ptr<models::VortexSystem> vortex_;
  std::vector<std::uint32_t> by_id_;
  std::vector<double> velocity_before_;
  std::vector<models::Solid> solids_;
  void order_spheres();
  void fill_solids(bool accelerations);  // solids_ from the spheres (after the drift)
  template <class System>
  void add_forces_of(const System& system);  // its last forces on the solids into the spheres' sums
  void add_fluid_forces();                   // of the fluid the world has
  template <class F>
  void each_fluid(F&& f) const {  // f on the fluid the world has (SPH or spring-mass)
    if (fluid_) f(*fluid_);
    if (spring_mass_) f(*spring_mass_);
  }
  [[nodiscard]] double wall_power(std::size_t body) const;  // the ledger's: the motion's and a belt's
};

}  // namespace cascade
