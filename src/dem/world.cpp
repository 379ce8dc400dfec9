#include "cascade/dem/world.hpp"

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
      bodies_(std::move(def.bodies), std::move(def.shapes), std::move(def.rigid_bodies)),
      coupling_(spheres_.settings().law, spheres_.settings().linear, spheres_.settings().materials) {
  // The groups' constructors computed their own forces; the first half kick needs the
  // coupling's too (its springs start, as theirs did, advanced by one dt).
  coupling_.add_forces(spheres_, bodies_, spheres_.settings().dt);
}

void World::step() {
  spheres_.start_step();
  bodies_.start_step();
  coupling_.add_forces(spheres_, bodies_, spheres_.settings().dt);
  bodies_.finish_step();
  spheres_.finish_step();
}

void World::restore(State st) {
  spheres_.restore(std::move(st.spheres));
  bodies_.restore(std::move(st.bodies), true);
  coupling_.restore(std::move(st.contacts));
}

}  // namespace cascade
