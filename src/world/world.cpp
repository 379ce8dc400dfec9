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

void World::step() {
  spheres_.start_step();
  bodies_.start_step();
  coupling_.add_forces(spheres_, bodies_, spheres_.settings().dt);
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
  const double a = spheres_.critical_time_step(), b = bodies_.critical_time_step();
  if (!(b > 0.0) || !std::isfinite(b)) return a;
  return std::min(a, b);
}

DemStats World::stats() const {
  DemStats s = spheres_.stats();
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
