// The groups of seed 000's models in a sphere scene (docs/world.md): a fluid (SPH or
// spring-mass) the spheres move through, fire that flows round them, vortons whose flow they turn.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "model_scene.hpp"

namespace cascade::scene_detail {

// A fluid in a sphere scene (docs/world.md, "Spheres in a fluid"): [sph] holds the SPH keys of
// an SPH scene's [model], or [spring_mass] the spring-mass keys; [[fluid]] (and for spring-mass
// [[soft_bodies]]) its lattice blocks, which leave out the spheres' places (lattice points
// closer to a sphere's centre than its radius plus half the spacing). dt, gravity, the domain
// and the plane walls are the spheres'.
void parse_fluid_group(const toml::table& root, Scene& scene) {
  const std::string_view file = scene.source;
  const toml::table* sph = table(root, "sph", file);
  const toml::table* springs = table(root, "spring_mass", file);
  const bool blocks = root.contains("fluid") || root.contains("soft_bodies");
  if (!sph && !springs && !blocks) return;
  if (sph && springs) throw input_error(file, line_of(*springs), "[spring_mass]: a scene holds one fluid, and [sph] is the other");
  if (!sph && !springs)
    throw input_error(file, line_of(*root.get(root.contains("fluid") ? "fluid" : "soft_bodies")),
                      "lattice blocks need an [sph] or a [spring_mass] table (docs/world.md)");
  const toml::table& keys = sph ? *sph : *springs;
  if (!blocks) throw input_error(file, line_of(keys), std::string(sph ? "[sph]" : "[spring_mass]") + ": no particles: add [[fluid]] blocks");
  if (sph && root.contains("soft_bodies"))
    throw input_error(file, line_of(*root.get("soft_bodies")), "[[soft_bodies]] are spring-mass lattices: they need [spring_mass]");
  const DemSettings& st = scene.settings;
  models::ModelDomain domain;
  domain.box = st.domain, domain.periodic = st.periodic, domain.max_speed = st.max_speed;
  FluidDef fluid;
  SpringMassDef spring_mass;
  if (sph) {
    models::SphSettings& ss = fluid.settings;
    sph_keys(Section(keys, "[sph]", file), ss, false);
    ss.dt = st.dt, ss.gravity = st.gravity, ss.walls = st.walls, ss.allow_large_dt = st.allow_large_dt, ss.domain = domain;
  } else {
    models::SpringMassSettings& sm = spring_mass.settings;
    spring_mass_keys(Section(keys, "[spring_mass]", file), sm, false);
    sm.dt = st.dt, sm.gravity = st.gravity, sm.walls = st.walls, sm.allow_large_dt = st.allow_large_dt, sm.domain = domain;
  }
  const double dx = sph ? fluid.settings.spacing : 2.0 * spring_mass.settings.radius;
  // The spheres binned by cells of the largest reach, for the places the lattice leaves out.
  const Particles& spheres = scene.particles;
  double reach = 0;
  for (std::size_t i = 0; i < spheres.size(); ++i) reach = std::max(reach, spheres.radius[i] + 0.5 * dx);
  const double cell = std::max(reach, dx);
  auto key = [&](const Vec3& x) {
    std::array<std::int64_t, 3> c{};
    for (int a = 0; a < 3; ++a) c[a] = static_cast<std::int64_t>(std::floor((x[a] - st.domain.min[a]) / cell));
    return c;
  };
  std::map<std::array<std::int64_t, 3>, std::vector<std::uint32_t>> bins;
  for (std::uint32_t i = 0; i < spheres.size(); ++i) bins[key({spheres.x[i], spheres.y[i], spheres.z[i]})].push_back(i);
  const auto taken = [&](const Vec3& x) {
    const auto c = key(x);
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dw = -1; dw <= 1; ++dw) {
          const auto at = bins.find({c[0] + dw, c[1] + dy, c[2] + dz});
          if (at == bins.end()) continue;
          for (std::uint32_t i : at->second) {
            const double r = spheres.radius[i] + 0.5 * dx;
            const Vec3 d{x[0] - spheres.x[i], x[1] - spheres.y[i], x[2] - spheres.z[i]};
            if (dot(d, d) < r * r) return true;
          }
        }
    return false;
  };
  models::ParticleSet& particles = sph ? fluid.particles : spring_mass.particles;
  LatticeBlocks lattice{file, dx, st.domain, st.walls, particles, sph ? nullptr : &spring_mass.bonds, {}, taken};
  for (const toml::table* t : tables(root, "fluid", file)) {
    Section f(*t, "[[fluid]]", file);
    f.check_unknown({"min", "max", "velocity"});
    lattice.fill(parse_block(f, false), false);
  }
  for (const toml::table* t : tables(root, "soft_bodies", file)) {
    Section f(*t, "[[soft_bodies]]", file);
    f.check_unknown({"min", "max", "velocity", "angular_velocity"});
    lattice.fill(parse_block(f, true), true);
  }
  if (particles.size() == 0) throw input_error(file, line_of(keys), "the lattice blocks hold no particle");
  if (sph) scene.fluid = std::move(fluid);
  else scene.spring_mass = std::move(spring_mass);
}

// [fire] (the keys of a fire scene's [model] without `kind`) and [[emitters]] in a sphere scene:
// fire among the spheres; dt, gravity and the domain (which fire particles leave) are theirs.
void parse_fire_group(const toml::table& root, Scene& scene, const std::string& base_dir) {
  const std::string_view file = scene.source;
  const toml::table* keys = table(root, "fire", file);
  if (keys && root.contains("vortex"))
    throw input_error(file, line_of(*keys), "[fire]: a scene with [vortex] carries its fire as the vortons' passive particles ([passive])");
  if (!keys && (!root.contains("emitters") || root.contains("vortex"))) return;
  if (!keys) throw input_error(file, line_of(*root.get("emitters")), "[[emitters]] need a [fire] table (docs/world.md)");
  models::FireSettings f;
  Section m(*keys, "[fire]", file);
  m.check_unknown({"ambient_temperature", "cooling", "drag_time", "wind", "turbulence", "turbulence_scale", "particle_mass",
                   "cell_size", "seed"});
  fire_keys(m, f);
  f.dt = scene.settings.dt, f.gravity = scene.settings.gravity, f.domain.box = scene.settings.domain;
  f.emitters = parse_emitters(root, file, base_dir);
  if (f.emitters.empty()) throw input_error(file, line_of(*keys), "[fire]: no [[emitters]]: a fire needs at least one");
  scene.fire = std::move(f);
}

// [vortex] (the keys of a vortex scene's [model] without `kind`), its [[rings]], [[vortons]] and
// [[lattices]], and [passive] with [[emitters]] in a sphere scene: vortons whose flow the
// spheres turn; dt, gravity and the domain are the spheres'.
void parse_vortex_group(const toml::table& root, Scene& scene, const std::string& base_dir) {
  const std::string_view file = scene.source;
  const toml::table* keys = table(root, "vortex", file);
  if (!keys) {
    for (const char* name : {"rings", "vortons", "lattices", "passive"})
      if (const toml::node* n = root.get(name))
        throw input_error(file, line_of(*n), std::string(name) + " need a [vortex] table (docs/world.md)");
    return;
  }
  VortexDef def;
  models::VortexSettings& v = def.settings;
  vortex_keys(Section(*keys, "[vortex]", file), v, false);
  v.dt = scene.settings.dt, v.gravity = scene.settings.gravity, v.allow_large_dt = scene.settings.allow_large_dt;
  v.domain.box = scene.settings.domain;
  vortex_particles(root, file, v, def.vortons);
  vortex_passive(root, file, base_dir, v);
  scene.vortex = std::move(def);
}

}  // namespace cascade::scene_detail
