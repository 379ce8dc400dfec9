#pragma once
/// \file Scene files (TOML): the format is documented with examples in docs/scene-format.md.

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cascade/core/device.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/dem/particle_flow.hpp"
#include "cascade/io/coarse_grain.hpp"
#include "cascade/models/fire.hpp"
#include "cascade/models/probes.hpp"
#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"
#include "cascade/models/vortex.hpp"
#include "cascade/world/world.hpp"

namespace cascade {

/// The [output] table.
struct OutputSettings {
  std::string dir = "out";
  std::uint64_t every = 0;              ///< steps between frames; 0: about 100 frames per run
  std::uint64_t stats_every = 0;        ///< steps between stats.csv rows besides the frames'; 0: at frames only
  std::vector<std::uint32_t> trajectory;  ///< particle ids written to trajectory.csv every frame
  std::uint64_t checkpoint_every = 0;   ///< steps between checkpoints; 0: none (but on errors)
  /// Checkpoints kept in `dir`: the newest this many named checkpoint_NNNNNN.bin (a checkpoint
  /// renamed by the user is never removed); 0 keeps all.
  std::uint64_t keep_checkpoints = 3;
  /// Every frame also contacts_NNNNNN.vtp and .csv (DEM scenes).
  bool contacts = false;
  /// Every frame's particles also carry the Love–Weber stress and the coordination number.
  bool stress = false;
  /// Coarse-grained fields every frame (fields_NNNNNN.vti) when fields.cell > 0.
  CoarseGrainSettings fields;
  /// The energy ledger: stats.csv gains `dissipated` and every named mesh wall `NAME_work`
  /// (docs/output.md "The energy ledger"; DemSettings::energy_ledger).
  bool energy = false;
  /// How the VTK files are written: `format = "binary"` (default; appended, zlib-compressed)
  /// or "ascii" (docs/output.md).
  VtkFormat format = VtkFormat::binary;
};

/// The [render] table: pictures of the frames when the run ends (docs/rendering.md).
struct RenderSettings {
  bool enabled = false;
  int width = 1280, height = 720;
  bool all_frames = false;                     ///< false: the last frame only
  std::optional<std::array<double, 6>> camera;  ///< eye, target; absent: fitted
  double fov_degrees = 40;
  std::string style = "auto";
  std::string color = "material";  ///< spheres coloured by (cascade render --color)
};

/// A scene of triangulated particles ([[shapes]] and particles with `shape = NAME`).
struct MeshScene {
  MeshSettings settings;
  std::vector<MeshShape> shapes;  ///< particle shapes, then the mesh walls
  RigidBodies bodies;             ///< particles (ids 0, 1, ... in scene order), then mesh walls
  /// The mesh walls' names (key `name`, default "wallK" with K its place among the [[walls]]
  /// tables, from 0) by body id: the columns of their force and torque in stats.csv.
  std::vector<std::pair<std::uint32_t, std::string>> wall_names;
};

/// A [[walls]] table by name.
struct WallRef {
  std::string name;
  std::vector<std::size_t> planes;
  std::optional<std::uint32_t> body_id;
  bool active = true;
  bool named = false;  ///< `name` given: a plane or box wall then has its load columns in stats.csv
};

/// One [[events]] entry: at the step boundary `step` (from `time` or `step`), in file order.
struct EventDef {
  enum class Action { kRemoveWall, kAddWall, kGravity, kMaterial, kCheckpoint };
  std::uint64_t step = 0;
  Action action = Action::kCheckpoint;
  std::size_t wall = 0;   ///< index into Scene::walls
  Vec3 gravity{};
  int material = -1;      ///< kMaterial: the index, and its values from then on
  Material values;
  std::size_t line = 0;
};

/// Which model a scene runs ([model] kind).
enum class ModelKind { kDem, kSph, kSpringMass, kFire, kVortex };

/// A scene of one of seed 000's particle models (kind sph, spring-mass, fire or vortex).
struct ModelScene {
  ModelKind kind = ModelKind::kDem;
  models::SphSettings sph;
  models::SpringMassSettings spring_mass;
  models::FireSettings fire;  ///< with its emitters; fire starts with no particles
  models::VortexSettings vortex;
  models::Vortons vortons;
  models::ParticleSet particles;    ///< ids 0, 1, ... in scene order
  std::vector<models::Bond> bonds;  ///< soft-body springs (spring-mass)
};

/// A scene: everything needed to build and run a DemSystem (spheres), a MeshSystem (when
/// `mesh` holds bodies), a World of both (is_world()) or a particle model (when model.kind is
/// not kDem). Particle ids are their places in the scene, whichever group they join.
struct Scene {
  std::string source;  ///< file name (or "built-in default scene") used in messages
  /// The text it was read from and the folder its file names are relative to (what
  /// write_scene_record keeps beside the run's output; the run frees the text once written).
  std::string text, base_dir;
  DemSettings settings;
  Particles particles;  ///< spheres; for a mesh scene empty (the bodies are in `mesh`)
  /// Spheres in the scene: particles.size(), or with a ShareOf over all processes.
  std::size_t sphere_count = 0;
  MeshScene mesh;
  [[nodiscard]] bool is_mesh() const { return mesh.bodies.size() > 0; }
  /// An SPH fluid the spheres move through ([sph] and [[fluid]]; docs/world.md).
  std::optional<FluidDef> fluid;
  /// Spring-mass water and soft bodies the spheres meet ([spring_mass], [[fluid]],
  /// [[soft_bodies]]; docs/world.md).
  std::optional<SpringMassDef> spring_mass;
  /// Fire among the spheres ([fire], [[emitters]]; docs/world.md).
  std::optional<models::FireSettings> fire;
  /// Vortons among the spheres ([vortex] and its tables; docs/world.md).
  std::optional<VortexDef> vortex;
  /// Spheres and mesh bodies (or mesh walls) together, or spheres in a fluid: a World
  /// (world/world.hpp).
  [[nodiscard]] bool is_world() const {
    return (is_mesh() && (particles.size() > 0 || !inserts.empty())) || fluid.has_value() || spring_mass.has_value() ||
           fire.has_value() || vortex.has_value();
  }
  /// [[insert]] and [[remove]]: spheres entering and leaving during the run (dem/particle_flow.hpp).
  std::vector<InsertDef> inserts;
  std::vector<RemoveDef> removes;
  /// Every [[walls]] table by its name (`name`, default "wallK"): its planes (indices into
  /// settings.walls; a box has six) or its mesh wall (a body id), and whether it starts active.
  std::vector<WallRef> walls;
  /// [[events]] in the order they happen (staged runs).
  std::vector<EventDef> events;
  ModelScene model;
  std::vector<models::Probe> probes;  ///< [[probes]]: columns of stats.csv
  RenderSettings render;
  std::uint64_t steps = 0;
  std::uint64_t seed = 1;
  OutputSettings output;
  /// [simulation] device: where the run steps (core/device.hpp); `cascade run --device` overrides it.
  Device device = Device::cpu;
  DecompositionSettings parallel;  ///< [parallel] ranks, balance_threshold (several processes)
};

/// The part of a sphere scene one process builds (several processes, docs/parallel.md): the
/// spheres at the positions it owns. The others are drawn and counted (ids stay the scene's
/// places) but not kept, except those within two of their radii of `box` (the owned
/// sub-domain), for the overlap check at the start.
struct SceneShare {
  std::function<bool(Vec3)> owns;
  Box box;
  /// Under mpirun (Halo::share_near; collective): random packings are then built near this
  /// process's box only. Without it every process draws them whole and keeps its share.
  std::function<std::vector<double>(std::span<const double>, std::size_t, double)> exchange;
};
/// Called once a scene's settings are read, before its particles: the share this process
/// builds, or none (every particle). A scene with [[shapes]] is always built whole.
using ShareOf = std::function<std::optional<SceneShare>(const Scene&)>;

/// Parses a scene; `name` prefixes every error ("NAME:LINE: message"). Throws cascade::Error
/// for malformed TOML, an unknown table or key, a wrong type, a missing or invalid value, a
/// particle outside the domain or overlapping generated particles. Mesh files named by the
/// scene are read relative to `base_dir`.
[[nodiscard]] Scene parse_scene(std::string_view text, std::string_view name, const std::string& base_dir = ".",
                                const ShareOf& share = {});

/// Reads and parses a scene file.
[[nodiscard]] Scene load_scene(const std::string& path, const ShareOf& share = {});

/// DIR/cascade_scene.toml: the scene's text after a comment naming its base folder, written
/// with the run's output so that a checkpoint in DIR resumes without naming its scene
/// (`cascade run --resume DIR/checkpoint_NNNNNN.bin`, Python's `cascade.resume(checkpoint)`).
/// Nothing is written over the scene's own file (a scene named so in its output folder).
void write_scene_record(const std::string& dir, const Scene& scene);
struct SceneRecord {
  std::string path, text, base_dir;
};
/// The scene recorded in DIR, if there is one.
[[nodiscard]] std::optional<SceneRecord> read_scene_record(const std::string& dir);

}  // namespace cascade
