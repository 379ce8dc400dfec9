#include "cascade/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "cascade/core/error.hpp"

namespace cascade {

namespace {

WorldDef checked(WorldDef def) {
  if (def.spheres.dt != def.bodies.dt) throw Error("a world's spheres and bodies must share one time step");
  if (def.spheres.gravity != def.bodies.gravity) throw Error("a world's spheres and bodies must share one gravity");
  if (def.spheres.materials.size() != def.bodies.materials.size())
    throw Error("a world's spheres and bodies must share one list of materials");
  if (def.fluid && def.spring_mass) throw Error("a world holds one fluid: SPH or spring-mass, not both");
  const auto same_clock = [&](double dt, const Vec3& gravity, const models::ModelDomain& domain) {
    if (dt != def.spheres.dt) throw Error("a world's spheres and fluid must share one time step");
    if (gravity != def.spheres.gravity) throw Error("a world's spheres and fluid must share one gravity");
    for (int a = 0; a < 3; ++a)
      if (domain.periodic[a] != def.spheres.periodic[a] || domain.box.min[a] != def.spheres.domain.min[a] ||
          domain.box.max[a] != def.spheres.domain.max[a])
        throw Error("a world's spheres and fluid must share one domain");
  };
  if (def.fluid) same_clock(def.fluid->settings.dt, def.fluid->settings.gravity, def.fluid->settings.domain);
  if (def.spring_mass)
    same_clock(def.spring_mass->settings.dt, def.spring_mass->settings.gravity, def.spring_mass->settings.domain);
  if (def.fire) {
    if (def.fire->dt != def.spheres.dt) throw Error("a world's spheres and fire must share one time step");
    if (def.fire->gravity != def.spheres.gravity) throw Error("a world's spheres and fire must share one gravity");
  }
  if (def.vortex) {
    if (def.vortex->settings.dt != def.spheres.dt) throw Error("a world's spheres and vortons must share one time step");
    if (def.vortex->settings.gravity != def.spheres.gravity) throw Error("a world's spheres and vortons must share one gravity");
  }
  if (def.fire && def.vortex) throw Error("a world holds fire or vortons (whose passive particles are fire), not both");
  return def;
}

}  // namespace

World::World(WorldDef def)
    : World(checked(std::move(def)), 0) {}

World::World(WorldDef&& def, int)
    : spheres_(std::move(def.spheres), std::move(def.particles)),
      bodies_(std::move(def.bodies), std::move(def.shapes), std::move(def.rigid_bodies)) {
  // The groups' constructors computed their own forces; the first half kick needs the
  // coupling's too (its springs start, as theirs did, advanced by one dt).
  coupling_.add_forces(spheres_, bodies_, spheres_.settings().dt);
  if (def.fluid || def.spring_mass) {
    order_spheres();
    fill_solids(false);  // at rest until the first step says otherwise
    if (def.fluid)
      fluid_ = std::make_unique<models::SphSystem>(std::move(def.fluid->settings), std::move(def.fluid->particles), solids_);
    if (def.spring_mass) {
      spring_mass_ = std::make_unique<models::SpringMassSystem>(
          std::move(def.spring_mass->settings), std::move(def.spring_mass->particles), std::move(def.spring_mass->bonds), solids_);
    }
    add_fluid_forces();
  }
  if (def.fire) {
    order_spheres();
    fill_solids(false);
    fire_ = std::make_unique<models::FireSystem>(std::move(*def.fire));
    fire_->set_solids(solids_);
  }
  if (def.vortex) {
    order_spheres();
    fill_solids(false);
    vortex_ = std::make_unique<models::VortexSystem>(std::move(def.vortex->settings), std::move(def.vortex->vortons));
    vortex_->set_solids(solids_);
  }
  start_ledger();
  // A sphere that starts deep in a body or a mesh wall (a generator's region crossing a wall)
  // would be shot out at the first step: refused, as for plane walls.
  const Particles& p = spheres_.particles();
  std::vector<std::pair<std::uint32_t, double>> radius_of(spheres_.owned_count());  // by id
  for (std::size_t s = 0; s < radius_of.size(); ++s) radius_of[s] = {p.id[s], p.radius[s]};
  std::sort(radius_of.begin(), radius_of.end());
  for (const SphereBodyContacts::Contact& c : coupling_.contacts()) {
    const MeshShape& shape = bodies_.shapes()[static_cast<std::size_t>(bodies_.bodies().shape[c.body])];
    const auto at = std::lower_bound(radius_of.begin(), radius_of.end(), std::pair{c.sphere, 0.0});
    const double radius = at->second;  // every contact's sphere is one of them
    const double depth = c.overlap - shape.margin;
    if (depth > 0.02 * radius)
      throw Error("particle " + std::to_string(c.sphere) + " starts " + std::to_string(100.0 * depth / radius) +
                  " % of its radius deep in " +
                  (shape.wall ? "the mesh wall '" + shape.name + "'"
                              : "mesh body " + std::to_string(bodies_.bodies().id[c.body]) + " ('" + shape.name + "')") +
                  ": move it, or the region it was generated in, out of the mesh");
  }
}

void World::order_spheres() {
  const Particles& p = spheres_.open_particles();
  const std::size_t n = spheres_.owned_count();
  bool valid = by_id_.size() == n;
  for (std::size_t k = 1; valid && k < n; ++k) valid = p.id[by_id_[k - 1]] < p.id[by_id_[k]];
  if (valid) return;  // (the ids at the slots still ascend: the same spheres in the same slots)
  by_id_.resize(n);
  for (std::uint32_t s = 0; s < n; ++s) by_id_[s] = s;
  std::sort(by_id_.begin(), by_id_.end(), [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });
}

void World::fill_solids(bool accelerations) {
  // The spheres as they are after the drift: centres, half-step velocities and spins, and the
  // acceleration of the half kick (2 (v½ − v) / dt = F/m + g, what the fluid's extrapolated
  // pressures need of a moving wall).
  const Particles& p = spheres_.open_particles();
  const double two_over_dt = 2.0 / spheres_.settings().dt;
  solids_.resize(by_id_.size());
  for (std::size_t k = 0; k < by_id_.size(); ++k) {
    const std::uint32_t s = by_id_[k];
    models::Solid& b = solids_[k];
    b.centre = {p.x[s], p.y[s], p.z[s]};
    b.velocity = {p.vx[s], p.vy[s], p.vz[s]};
    b.spin = {p.wx[s], p.wy[s], p.wz[s]};
    b.radius = p.radius[s];
    b.acceleration = {0, 0, 0};
    if (accelerations)
      for (int a = 0; a < 3; ++a) b.acceleration[a] = (b.velocity[a] - velocity_before_[3 * k + a]) * two_over_dt;
  }
}

void World::add_fluid_forces() {
  each_fluid([&](const auto& system) { add_forces_of(system); });
}

template <class System>
void World::add_forces_of(const System& system) {
  const DemSystem::ForceArrays f = spheres_.coupled_forces();
  const std::span<const Vec3> force = system.solid_forces(), torque = system.solid_torques();
  for (std::size_t k = 0; k < by_id_.size(); ++k) {
    const std::uint32_t s = by_id_[k];
    f.fx[s] += force[k][0], f.fy[s] += force[k][1], f.fz[s] += force[k][2];
    f.tx[s] += torque[k][0], f.ty[s] += torque[k][1], f.tz[s] += torque[k][2];
  }
}

void World::step() {
  const bool fluid = fluid_ || spring_mass_;
  const bool effects = fire_ || vortex_;  // massless: the spheres feel nothing of them
  if (fluid || effects) {  // the velocities before the first half kick, by id
    // One gravity: while the fluid's ramps up (gravity_ramp), the other groups' follows it.
    if (fluid_ && spheres_.time() < fluid_->settings().gravity_ramp + spheres_.settings().dt) {
      const Vec3 g = fluid_->gravity_now();
      spheres_.set_gravity(g), bodies_.set_gravity(g);
    }
    order_spheres();
    const Particles& p = spheres_.open_particles();
    velocity_before_.resize(3 * by_id_.size());
    for (std::size_t k = 0; k < by_id_.size(); ++k) {
      const std::uint32_t s = by_id_[k];
      velocity_before_[3 * k] = p.vx[s], velocity_before_[3 * k + 1] = p.vy[s], velocity_before_[3 * k + 2] = p.vz[s];
    }
  }
  spheres_.start_step();
  bodies_.start_step();
  coupling_.add_forces(spheres_, bodies_, spheres_.settings().dt);
  if (fluid || effects) {  // the fluid's step, with the spheres where they now are; its forces into theirs
    order_spheres();
    fill_solids(true);
    each_fluid([&](auto& system) {
      system.set_solids(solids_);
      system.step();
    });
    add_fluid_forces();
    if (fire_) fire_->set_solids(solids_), fire_->step();
    if (vortex_) vortex_->set_solids(solids_), vortex_->step();
  }
  bodies_.finish_step();
  spheres_.finish_step();
  if (wall_work_.empty()) return;
  // The forces of one evaluation act for a step about it (velocity Verlet's two half kicks): the
  // trapezoid over the steps' powers is the work of those impulses.
  const double dt = spheres_.settings().dt;
  for (std::size_t i = 0; i < wall_work_.size(); ++i) {
    if (bodies_.bodies().inv_mass[i] > 0.0) continue;  // a free body: its motion is not prescribed
    const double now = wall_power(i);
    wall_work_[i] += 0.5 * (wall_power_[i] + now) * dt;
    wall_power_[i] = now;
  }
}

double World::wall_power(std::size_t i) const { return bodies_.power(i) + coupling_.surface_power(i); }

void World::start_ledger() {
  if (!spheres_.settings().energy_ledger) return;
  const std::size_t n = bodies_.bodies().size();
  wall_work_.assign(n, 0.0);
  wall_power_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    if (!(bodies_.bodies().inv_mass[i] > 0.0)) wall_power_[i] = wall_power(i);
}

double World::critical_time_step() const {
  double a = spheres_.critical_time_step();
  const double b = bodies_.critical_time_step();
  each_fluid([&](const auto& system) { a = std::min(a, system.critical_time_step()); });
  if (!(b > 0.0) || !std::isfinite(b)) return a;
  return std::min(a, b);
}

World::State World::state() const {
  State st{spheres_.step_count(), spheres_.state(), bodies_.state(), coupling_.contacts(), coupling_.stats().dissipated,
           wall_work_, wall_power_, std::nullopt, {}, std::nullopt, std::nullopt};
  if (fluid_) st.fluid = fluid_->state(), st.solids = solids_;
  if (spring_mass_) st.fluid = spring_mass_->state(), st.solids = solids_;
  if (fire_) st.fire = fire_->state(), st.solids = solids_;
  if (vortex_) st.vortex = vortex_->state(), st.solids = solids_;
  return st;
}

DemStats World::stats() const {
  DemStats s = spheres_.stats();
  if (fluid_) {  // the fluid's energies join the spheres' (its pressure energy is not counted)
    const models::SphStats f = fluid_->stats();
    s.kinetic += f.energy.kinetic, s.potential += f.energy.potential;
  }
  if (spring_mass_) {
    const models::SpringMassStats f = spring_mass_->stats();
    s.kinetic += f.energy.kinetic, s.potential += f.energy.potential, s.elastic += f.elastic;
    s.contacts += f.contacts, s.max_overlap = std::max(s.max_overlap, f.max_overlap);
  }
  const MeshStats b = bodies_.stats();
  const SphereBodyContacts::Stats c = coupling_.stats();
  s.kinetic += b.kinetic, s.rotational += b.rotational, s.potential += b.potential;
  s.elastic += b.elastic + c.elastic;
  s.contacts += b.contacts + c.contacts;
  s.max_overlap = std::max({s.max_overlap, b.max_overlap, c.max_overlap});
  s.dissipated += b.dissipated + c.dissipated;
  return s;
}

void World::restore(State st) {
  if (st.spheres.step != st.bodies.step) throw Error("a world's state must hold both groups at one step");
  spheres_.restore(std::move(st.spheres));
  bodies_.restore(std::move(st.bodies));
  coupling_.restore(std::move(st.contacts), st.coupling_dissipated);
  if (fluid_ || spring_mass_) {
    if (!st.fluid) throw Error("checkpoint: this world has a fluid, the checkpoint none");
    if (st.fluid->step != st.spheres.step) throw Error("checkpoint: the fluid and the spheres are at different steps");
    if (st.solids.size() != spheres_.owned_count())
      throw Error("checkpoint: the fluid saw " + std::to_string(st.solids.size()) + " spheres, the world has " +
                  std::to_string(spheres_.owned_count()));
    // The solids as the last evaluation saw them, so that the fluid's restored forces and
    // accelerations are the through run's (the spheres' forces already hold them).
    order_spheres();
    const Particles& p = spheres_.open_particles();
    for (std::size_t k = 0; k < by_id_.size(); ++k)
      if (st.solids[k].radius != p.radius[by_id_[k]])
        throw Error("checkpoint: the fluid saw sphere " + std::to_string(p.id[by_id_[k]]) + " with another radius");
    solids_ = std::move(st.solids);
    each_fluid([&](auto& system) {
      system.set_solids(solids_);
      system.restore(std::move(*st.fluid));
    });
  } else if (st.fluid) {
    throw Error("checkpoint: it holds a fluid, this world has none");
  }
  // Fire and vortons: their solids are the fluid's (restored above) or, alone, their own.
  const auto effect_solids = [&](const char* what) {
    if (fluid_ || spring_mass_) return;
    if (st.solids.size() != spheres_.owned_count())
      throw Error(std::string("checkpoint: the ") + what + " saw " + std::to_string(st.solids.size()) +
                  " spheres, the world has " + std::to_string(spheres_.owned_count()));
    order_spheres();
    solids_ = std::move(st.solids);
  };
  if (fire_) {
    if (!st.fire) throw Error("checkpoint: this world has fire, the checkpoint none");
    if (st.fire->step != st.spheres.step) throw Error("checkpoint: the fire and the spheres are at different steps");
    effect_solids("fire");
    fire_->set_solids(solids_);
    fire_->restore(std::move(*st.fire));
  } else if (st.fire) {
    throw Error("checkpoint: it holds fire, this world has none");
  }
  if (vortex_) {
    if (!st.vortex) throw Error("checkpoint: this world has vortons, the checkpoint none");
    if (st.vortex->step != st.spheres.step) throw Error("checkpoint: the vortons and the spheres are at different steps");
    effect_solids("vortons");
    vortex_->set_solids(solids_);
    vortex_->restore(std::move(*st.vortex));
  } else if (st.vortex) {
    throw Error("checkpoint: it holds vortons, this world has none");
  }
  if (!spheres_.settings().energy_ledger) return;
  const std::size_t n = bodies_.bodies().size();
  if (st.wall_work.empty() && st.wall_power.empty()) {  // written without the ledger: it starts here
    wall_work_.assign(n, 0.0);
    wall_power_.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)  // (a belt's part of the restored step is not known)
      if (!(bodies_.bodies().inv_mass[i] > 0.0)) wall_power_[i] = bodies_.power(i);
    return;
  }
  if (st.wall_work.size() != n || st.wall_power.size() != n)
    throw Error("checkpoint: the wall work is kept for " + std::to_string(st.wall_work.size()) + " bodies, the world has " +
                std::to_string(n));
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(st.wall_work[i]) || !std::isfinite(st.wall_power[i]))
      throw Error("checkpoint: a wall's work or power is not a finite number");
  wall_work_ = std::move(st.wall_work);
  wall_power_ = std::move(st.wall_power);
}

}  // namespace cascade
