#pragma once
/// \file Scene files (TOML): the format is documented with examples in docs/scene-format.md.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "cascade/dem/dem_system.hpp"

namespace cascade {

/// The [output] table.
struct OutputSettings {
  std::string dir = "out";
  std::uint64_t every = 0;              ///< steps between frames; 0: about 100 frames per run
  std::vector<std::uint32_t> trajectory;  ///< particle ids written to trajectory.csv every frame
  std::uint64_t checkpoint_every = 0;   ///< steps between checkpoints; 0: none (but on errors)
};

/// A scene: everything needed to build and run a DemSystem.
struct Scene {
  std::string source;  ///< file name (or "built-in default scene") used in messages
  DemSettings settings;
  Particles particles;
  std::uint64_t steps = 0;
  std::uint64_t seed = 1;
  OutputSettings output;
};

/// Parses a scene; `name` prefixes every error ("NAME:LINE: message"). Throws cascade::Error
/// for malformed TOML, an unknown table or key, a wrong type, a missing or invalid value, a
/// particle outside the domain or overlapping generated particles.
[[nodiscard]] Scene parse_scene(std::string_view text, std::string_view name);

/// Reads and parses a scene file.
[[nodiscard]] Scene load_scene(const std::string& path);

}  // namespace cascade
