#pragma once
// Private to src/io: the parts of scene parsing that are not sphere/mesh DEM.

#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "cascade/io/scene.hpp"

namespace cascade::scene_detail {

/// [[probes]] tables (any model, DEM included); `particles` bounds nothing but is kept for
/// messages. Throws cascade::Error naming the line for unknown kinds, axes or duplicate names.
[[nodiscard]] std::vector<models::Probe> parse_probes(const toml::table& root, std::string_view file);

/// The [render] table (any scene).
[[nodiscard]] RenderSettings parse_render(const toml::table& root, std::string_view file);

/// The rest of a scene whose [model] kind is "sph", "spring-mass" or "fire"; `scene` already
/// has its source and the kind. Mesh files (surface emitters) are read relative to base_dir.
void parse_model_scene(const toml::table& root, Scene& scene, const std::string& base_dir);

/// [sph] or [spring_mass] and [[fluid]] (and [[soft_bodies]]) of a sphere scene: its fluid
/// (Scene::fluid, Scene::spring_mass), once the spheres, the domain and the walls are read;
/// nothing without these tables.
void parse_fluid_group(const toml::table& root, Scene& scene);

}  // namespace cascade::scene_detail
