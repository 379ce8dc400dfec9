#pragma once
// Private to src/io: the parts of scene parsing that are not sphere/mesh DEM.

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "cascade/io/scene.hpp"
#include "scene_section.hpp"

namespace cascade::scene_detail {

/// [[probes]] tables (any model, DEM included); `particles` bounds nothing but is kept for
/// messages. Throws cascade::Error naming the line for unknown kinds, axes or duplicate names.
[[nodiscard]] std::vector<models::Probe> parse_probes(const toml::table& root, std::string_view file);

/// The [render] table (any scene).
[[nodiscard]] RenderSettings parse_render(const toml::table& root, std::string_view file);

/// The rest of a scene whose [model] kind is "sph", "spring-mass" or "fire"; `scene` already
/// has its source and the kind. Mesh files (surface emitters) are read relative to base_dir.
void parse_model_scene(const toml::table& root, Scene& scene, const std::string& base_dir);

// Used by the model scenes (model_scene.cpp) and by the models' groups of a sphere scene
// (world_scene.cpp).

/// The SPH keys of [model] (with `kind`) or [sph] into ss; the spring-mass keys of [model] or
/// [spring_mass] into sm; the fire keys of [model] (fire) or [passive] (vortex) into f.
void sph_keys(const Section& m, models::SphSettings& ss, bool with_kind);
void spring_mass_keys(const Section& m, models::SpringMassSettings& sm, bool with_kind);
void fire_keys(const Section& m, models::FireSettings& f);
/// The vortex keys of [model] (with `kind`) or [vortex]; the vortons of [[rings]], [[vortons]]
/// and [[lattices]] inside v's domain; the passive particles of [passive] and [[emitters]].
void vortex_keys(const Section& m, models::VortexSettings& v, bool with_kind);
void vortex_particles(const toml::table& root, std::string_view file, const models::VortexSettings& v, models::Vortons& out);
void vortex_passive(const toml::table& root, std::string_view file, const std::string& base_dir, models::VortexSettings& v);
/// [[emitters]] of a fire or vortex scene (mesh files relative to base_dir).
[[nodiscard]] std::vector<models::Emitter> parse_emitters(const toml::table& root, std::string_view file,
                                                          const std::string& base_dir);

/// A [[fluid]] or [[soft_bodies]] block: [min, max], velocity and (soft bodies) spin.
struct Block {
  Vec3 min, max, velocity, spin;
  std::size_t line;
  std::string what;
};
[[nodiscard]] Block parse_block(const Section& s, bool spin);

// Lattice blocks ([[fluid]], [[soft_bodies]]): each [min, max] filled with a cubic lattice of
// spacing dx (points at min + (k + ½) dx), checked against the domain, the walls and the blocks
// before it; soft bodies get springs to their lattice neighbours.
struct LatticeBlocks {
  std::string_view file;
  double dx;
  const Box& box;
  const std::vector<Wall>& walls;
  models::ParticleSet& p;
  std::vector<models::Bond>* bonds;
  std::vector<Block> blocks;
  /// Lattice points it returns true for are left out (the spheres' places in a fluid).
  std::function<bool(const Vec3&)> taken = {};
  void fill(const Block& b, bool bonded);
};

/// [sph] or [spring_mass] and [[fluid]] (and [[soft_bodies]]) of a sphere scene: its fluid
/// (Scene::fluid, Scene::spring_mass), once the spheres, the domain and the walls are read;
/// nothing without these tables.
void parse_fluid_group(const toml::table& root, Scene& scene);
/// [fire] and [[emitters]] of a sphere scene: fire among the spheres (Scene::fire).
void parse_fire_group(const toml::table& root, Scene& scene, const std::string& base_dir);
/// [vortex], [[rings]], [[vortons]], [[lattices]], [passive] and [[emitters]] of a sphere scene:
/// vortons among the spheres (Scene::vortex).
void parse_vortex_group(const toml::table& root, Scene& scene, const std::string& base_dir);

}  // namespace cascade::scene_detail
