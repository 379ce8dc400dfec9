#include "cascade/io/scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <sstream>

#include <toml++/toml.h>

#include "cascade/core/checked.hpp"
#include "cascade/core/atomic_file.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/generators.hpp"
#include "cascade/geometry/shapes.hpp"
#include "cascade/grid/neighbor_pairs.hpp"
#include "model_scene.hpp"
#include "scene_section.hpp"

namespace cascade {

using namespace scene_detail;

namespace {

// [simulation]: the time step and the run's length, gravity, the contact law and its keys, the
// seed, the mesh particles' narrow phase.
void parse_simulation(const toml::table& root, std::string_view file, Scene& scene) {
  DemSettings& st = scene.settings;
  const toml::table* sim = table(root, "simulation", file);
  if (!sim) throw input_error(file, 1, "missing [simulation] table");
  Section s(*sim, "[simulation]", file);
  s.check_unknown({"dt", "steps", "duration", "gravity", "contact_law", "seed", "force_dt", "skin",
                   "normal_stiffness", "tangential_stiffness_ratio", "characteristic_speed", "max_speed",
                   "narrowphase", "device"});
  st.dt = s.positive("dt");
  scene.device = simulation_device(s);
  scene.steps = simulation_steps(s, st.dt);
  st.gravity = s.vec3("gravity").value_or(Vec3{0, 0, 0});
  const std::string law = s.text("contact_law").value_or("hertz-mindlin");
  if (law == "hertz-mindlin") st.law = ContactLaw::kHertzMindlin;
  else if (law == "linear") st.law = ContactLaw::kLinear;
  else s.fail(s.node("contact_law"), "contact_law must be \"hertz-mindlin\" or \"linear\", got \"" + law + "\"");
  scene.seed = s.count("seed").value_or(1);
  st.allow_large_dt = s.flag("force_dt").value_or(false);
  if (s.has("skin")) st.skin = s.positive("skin");
  if (s.has("normal_stiffness")) st.linear.normal = s.positive("normal_stiffness");
  if (s.has("tangential_stiffness_ratio")) st.linear.tangential_ratio = s.positive("tangential_stiffness_ratio");
  if (s.has("characteristic_speed")) st.linear.characteristic_speed = s.positive("characteristic_speed");
  if (s.has("max_speed")) st.max_speed = s.positive("max_speed");
  MeshSettings& ms = scene.mesh.settings;
  if (const auto np = s.text("narrowphase")) {
    const auto m = narrowphase::parse_method(*np);
    if (!m) s.fail(s.node("narrowphase"), "narrowphase must be \"exact\", \"penalty\", \"hybrid-pair\" or \"hybrid-batch\"");
    ms.method = *m;
  }

}

// [parallel]: the force strategy and the process grid.
void parse_parallel(const toml::table& root, std::string_view file, Scene& scene) {
  DemSettings& st = scene.settings;
  if (const toml::table* par = table(root, "parallel", file)) {
    Section q(*par, "[parallel]", file);
    q.check_unknown({"strategy", "ranks", "balance_threshold"});
    const std::string strategy = q.text("strategy").value_or("spatial");
    if (strategy == "spatial") st.strategy = ForceStrategy::kSpatial;
    else if (strategy == "pairs") st.strategy = ForceStrategy::kPairs;
    else q.fail(q.node("strategy"), "strategy must be \"spatial\" or \"pairs\", got \"" + strategy + "\"");
    if (q.has("ranks")) {
      const toml::array* a = q.node("ranks").as_array();
      if (!a || a->size() != 3 ||
          !std::all_of(a->begin(), a->end(), [](const toml::node& e) {
            return e.is_integer() && e.value<std::int64_t>().value() > 0 && e.value<std::int64_t>().value() <= 4096;
          }))
        q.fail(q.node("ranks"), "key 'ranks' must be an array of 3 integers in 1 .. 4096 (processes along x, y, z)");
      for (std::size_t i = 0; i < 3; ++i) scene.parallel.ranks[i] = static_cast<int>((*a)[i].value<std::int64_t>().value());
    }
    if (const auto t = q.number("balance_threshold")) {
      if (!(*t >= 0.0)) q.fail(q.node("balance_threshold"), "key 'balance_threshold' must be a number >= 0");
      scene.parallel.balance_threshold = *t;
    }
  }

}

void parse_domain(const toml::table& root, std::string_view file, DemSettings& st) {
  const toml::table* dom = table(root, "domain", file);
  if (!dom) throw input_error(file, 1, "missing [domain] table");
  Section d(*dom, "[domain]", file);
  d.check_unknown({"min", "max", "periodic"});
  st.domain.min = d.required_vec3("min");
  st.domain.max = d.required_vec3("max");
  for (int a = 0; a < 3; ++a)
    if (!(st.domain.max[a] > st.domain.min[a])) d.fail(d.node("max"), "max must be greater than min on every axis");
  if (d.has("periodic")) {
    const toml::array* a = d.node("periodic").as_array();
    if (!a || a->size() != 3 || !std::all_of(a->begin(), a->end(), [](const toml::node& e) { return e.is_boolean(); }))
      d.fail(d.node("periodic"), "key 'periodic' must be an array of 3 booleans");
    for (std::size_t i = 0; i < 3; ++i) st.periodic[i] = (*a)[i].value<bool>().value();
  }

}

void parse_broadphase(const toml::table& root, std::string_view file, DemSettings& st) {
  if (const toml::table* bp = table(root, "broadphase", file)) {
    Section b(*bp, "[broadphase]", file);
    b.check_unknown({"kind", "ratio", "levels"});
    const std::string kind = b.text("kind").value_or("uniform");
    if (kind == "uniform") st.broadphase = BroadPhase::kUniform;
    else if (kind == "multilevel") st.broadphase = BroadPhase::kMultilevel;
    else b.fail(b.node("kind"), "kind must be \"uniform\" or \"multilevel\", got \"" + kind + "\"");
    if (b.has("ratio")) {
      st.level_ratio = b.required_number("ratio");
      if (!(st.level_ratio > 1.0)) b.fail(b.node("ratio"), "ratio must be greater than 1");
    }
    if (const auto levels = b.count("levels")) {
      if (*levels < 1 || *levels > 64) b.fail(b.node("levels"), "levels must lie in 1 .. 64");
      st.max_levels = static_cast<int>(*levels);
    }
  }

}

void parse_materials(const toml::table& root, std::string_view file, DemSettings& st) {
  for (const toml::table* t : tables(root, "materials", file)) {
    Section m(*t, "[[materials]]", file);
    m.check_unknown({"name", "density", "youngs_modulus", "poisson_ratio", "restitution", "friction", "rolling_friction",
                     "cohesion_energy_density", "surface_tension", "contact_angle", "liquid_volume",
                     "work_of_adhesion"});
    Material mat;
    mat.name = m.text("name").value_or("");
    if (mat.name.empty()) m.fail("missing key 'name'");
    for (const Material& other : st.materials)
      if (other.name == mat.name) m.fail(m.node("name"), "material '" + mat.name + "' is defined twice");
    mat.density = m.positive("density");
    mat.youngs_modulus = m.positive("youngs_modulus");
    mat.poisson_ratio = m.required_number("poisson_ratio");
    if (!(mat.poisson_ratio > -1.0 && mat.poisson_ratio < 0.5)) m.fail(m.node("poisson_ratio"), "poisson_ratio must lie in (-1, 0.5)");
    mat.restitution = m.required_number("restitution");
    if (!(mat.restitution > 0.0 && mat.restitution <= 1.0)) m.fail(m.node("restitution"), "restitution must lie in (0, 1]");
    mat.friction = m.number("friction").value_or(0.0);
    if (mat.friction < 0.0) m.fail(m.node("friction"), "friction must be >= 0");
    mat.rolling_friction = m.number("rolling_friction").value_or(0.0);
    if (mat.rolling_friction < 0.0) m.fail(m.node("rolling_friction"), "rolling_friction must be >= 0");
    mat.cohesion_energy_density = m.number("cohesion_energy_density").value_or(0.0);
    if (!(mat.cohesion_energy_density >= 0.0) || !std::isfinite(mat.cohesion_energy_density))
      m.fail(m.node("cohesion_energy_density"), "cohesion_energy_density must be a number >= 0 [J/m^3]");
    mat.surface_tension = m.number("surface_tension").value_or(0.0);
    mat.contact_angle = m.number("contact_angle").value_or(0.0);
    mat.liquid_volume = m.number("liquid_volume").value_or(0.0);
    if (!(mat.surface_tension >= 0.0) || !std::isfinite(mat.surface_tension))
      m.fail(m.node("surface_tension"), "surface_tension must be a number >= 0 [N/m]");
    if (!(mat.contact_angle >= 0.0 && mat.contact_angle < 90.0))
      m.fail(m.node("contact_angle"), "contact_angle must lie in [0, 90) degrees (a wetting liquid)");
    if (!(mat.liquid_volume >= 0.0) || !std::isfinite(mat.liquid_volume))
      m.fail(m.node("liquid_volume"), "liquid_volume must be a number >= 0 [m^3 per bridge]");
    if ((mat.liquid_volume > 0.0) != (mat.surface_tension > 0.0))
      m.fail(m.has("liquid_volume") ? m.node("liquid_volume") : m.node("surface_tension"),
             "a liquid bridge needs both liquid_volume and surface_tension");
    mat.work_of_adhesion = m.number("work_of_adhesion").value_or(0.0);
    if (!(mat.work_of_adhesion >= 0.0) || !std::isfinite(mat.work_of_adhesion))
      m.fail(m.node("work_of_adhesion"), "work_of_adhesion must be a number >= 0 [J/m^2]");
    if (mat.work_of_adhesion > 0.0 && st.law != ContactLaw::kHertzMindlin)
      m.fail(m.node("work_of_adhesion"), "work_of_adhesion (JKR adhesion) needs contact_law = \"hertz-mindlin\"");
    st.materials.push_back(mat);
  }
  if (st.materials.empty()) throw input_error(file, 1, "no [[materials]]: at least one material is needed");

}


// [output]: trajectory ids are particles' places in the scene (0 .. count - 1).
void parse_output(const toml::table& root, std::string_view file, Scene& scene) {
  if (const toml::table* out = table(root, "output", file)) {
    Section o(*out, "[output]", file);
    o.check_unknown({"dir", "every", "stats_every", "trajectory", "checkpoint_every", "keep_checkpoints", "contacts", "stress",
                     "fields", "energy", "format"});
    scene.output.contacts = o.flag("contacts").value_or(false);
    scene.output.energy = o.flag("energy").value_or(false);
    scene.settings.energy_ledger = scene.mesh.settings.energy_ledger = scene.output.energy;
    scene.output.stress = o.flag("stress").value_or(false);
    if (o.has("fields")) {
      const toml::table* t = o.node("fields").as_table();
      if (!t) o.fail(o.node("fields"), "fields must be a table: fields = { cell = 0.005, width = 0.003 } [m]");
      Section fs(*t, "[output] fields", file);
      fs.check_unknown({"cell", "width"});
      scene.output.fields.cell = fs.positive("cell");
      if (fs.has("width")) scene.output.fields.width = fs.positive("width");
      const Box& d = scene.settings.domain;
      double points = 1;
      for (int a = 0; a < 3; ++a) points *= std::floor((d.max[a] - d.min[a]) / scene.output.fields.cell) + 1;
      if (points > 1e7) fs.fail(fs.node("cell"), "the cell puts more than 10^7 grid points in the domain");
    }
    read_output(o, scene.output);
    if (o.has("trajectory")) {
      const toml::array* a = o.node("trajectory").as_array();
      if (!a) o.fail(o.node("trajectory"), "key 'trajectory' must be an array of particle ids");
      for (const toml::node& e : *a) {
        if (!e.is_integer() || e.value<std::int64_t>().value() < 0 ||
            static_cast<std::uint64_t>(e.value<std::int64_t>().value()) >= scene.sphere_count)
          o.fail(e, "trajectory ids must be particle ids from 0 to " + std::to_string(scene.sphere_count - 1));
        scene.output.trajectory.push_back(static_cast<std::uint32_t>(e.value<std::int64_t>().value()));
      }
    }
  }

}

// What the mesh bodies share with the spheres in a world: the clock, gravity, materials, walls.
void share_settings(const DemSettings& st, MeshSettings& ms) {
  ms.dt = st.dt;
  ms.gravity = st.gravity;
  ms.materials = st.materials;
  ms.walls = st.walls;
  ms.domain = st.domain;
  ms.normal_stiffness = st.linear.normal;
  ms.characteristic_speed = st.linear.characteristic_speed;
  ms.tangential_ratio = st.linear.tangential_ratio;
  ms.allow_large_dt = st.allow_large_dt;
  ms.max_speed = st.max_speed;
}

// The groups: mesh particles (every particle has a shape: rigid bodies), spheres, or both (or
// spheres with mesh walls): a world of both groups coupled by sphere–body contacts
// (docs/world.md); keys the scene's groups would not use are refused by name.
void assemble_groups(const toml::table& root, std::string_view file, const ParticleOrigins& placed,
                     std::vector<MeshWall>& mesh_walls, Scene& scene) {
  DemSettings& st = scene.settings;
  MeshSettings& ms = scene.mesh.settings;
  std::vector<MeshShape>& shapes = scene.mesh.shapes;
  const Particles& p = scene.particles;
  const std::vector<int>& shape_of = placed.shape_of;
  const std::vector<std::array<double, 4>>& orientation_of = placed.orientation_of;
  const toml::table* sim = table(root, "simulation", file);
  const bool any_shape = std::any_of(shape_of.begin(), shape_of.end(), [](int k) { return k >= 0; });
  const bool any_sphere = placed.any_sphere;
  const bool world = (any_sphere || !scene.inserts.empty()) && (any_shape || !mesh_walls.empty());
  const bool bodies_only = any_shape && !any_sphere;

  // Keys the scene's model would not use are refused by name: nothing in a scene is ignored.
  {
    const Section keys(*sim, "[simulation]", file);
    auto refuse = [&](std::initializer_list<std::string_view> names, const std::string& why) {
      for (std::string_view key : names)
        if (keys.has(key)) keys.fail(keys.node(key), "key '" + std::string(key) + "' " + why);
    };
    if (bodies_only) {
      refuse({"contact_law", "skin"},
             "does not apply to mesh particles (their contacts are a linear spring-dashpot in the margin: docs/mesh-dem.md)");
      for (const char* table_name : {"parallel", "broadphase"})
        if (const toml::node* n = root.get(table_name))
          throw input_error(file, line_of(*n), std::string("[") + table_name + "] applies to sphere scenes, not to mesh particles");
    } else {
      if (!any_shape) refuse({"narrowphase"}, "applies to mesh particles only (scenes with [[shapes]])");
      if (st.law == ContactLaw::kHertzMindlin) {
        refuse({"tangential_stiffness_ratio"},
               "applies to contact_law = \"linear\" only (Hertz–Mindlin takes its stiffness from the materials)");
        if (!any_shape)
          refuse({"normal_stiffness", "characteristic_speed"},
                 "applies to contact_law = \"linear\" only (Hertz–Mindlin takes its stiffness from the materials)");
      }
    }
  }
  if (any_shape || world) {
    if (st.periodic[0] || st.periodic[1] || st.periodic[2])
      throw input_error(file, 1, std::string("[domain]: periodic boundaries are not available for ") +
                                     (world ? "scenes with mesh bodies or mesh walls" : "mesh particles"));
    share_settings(st, ms);
    RigidBodies& bodies = scene.mesh.bodies;
    Particles spheres;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const int mat = p.material[i];
      if (shape_of[i] < 0) {
        spheres.append(p, i);
        continue;
      }
      const MeshShape& sh = shapes[static_cast<std::size_t>(shape_of[i])];
      bodies.add(static_cast<std::uint32_t>(i), sh, shape_of[i], &st.materials[static_cast<std::size_t>(mat)], mat,
                 {p.x[i], p.y[i], p.z[i]}, orientation_of[i], {p.vx[i], p.vy[i], p.vz[i]}, {p.wx[i], p.wy[i], p.wz[i]});
    }
    std::size_t wall_id = scene.sphere_count;  // mesh walls: the ids after the particles'
    for (MeshWall& w : mesh_walls) {
      shapes.push_back(std::move(w.shape));
      const int index = static_cast<int>(shapes.size() - 1);
      const auto id = static_cast<std::uint32_t>(wall_id++);
      bodies.add(id, shapes.back(), index, w.material >= 0 ? &st.materials[static_cast<std::size_t>(w.material)] : nullptr,
                 w.material, w.position, {1, 0, 0, 0}, w.motion.at(0.0).velocity, {0, 0, 0});
      if (beyond_constant_velocity(w.motion)) ms.wall_motions.push_back({id, w.motion});
      scene.mesh.wall_names.emplace_back(id, w.name);
      for (WallRef& ref : scene.walls)
        if (ref.name == w.name) ref.body_id = id;
    }
    for (std::uint32_t id : scene.output.trajectory)
      if (world && shape_of[id] >= 0)
        throw input_error(file, 1, "[output] trajectory: particle " + std::to_string(id) +
                                       " is a mesh body; in a scene with spheres and bodies trajectory.csv follows spheres");
    scene.sphere_count -= p.size() - spheres.size();
    scene.particles = std::move(spheres);
  } else if (!shapes.empty()) {
    // Shapes defined but unused: harmless, but say so rather than silently ignoring them.
    throw input_error(file, 1, "[[shapes]] are defined but no particle uses one (give particles 'shape = NAME')");
  }
}

// What a world with a fluid cannot do yet, refused by name rather than run wrong.
void check_fluid_world(const toml::table& root, std::string_view file, Scene& scene) {
  const auto refuse = [&](const char* name, const std::string& why) {
    if (const toml::node* n = root.get(name)) throw input_error(file, line_of(*n), why);
  };
  refuse("shapes", "[[shapes]]: mesh particles do not meet the fluid yet (a fluid takes spheres and plane or box walls)");
  for (const toml::table* t : tables(root, "walls", file))
    if (const auto type = (*t)["type"].value<std::string>(); type && *type == "mesh")
      throw input_error(file, line_of(*t), "[[walls]]: a mesh wall does not hold the fluid yet (it sees plane and box walls)");
  refuse("insert", "[[insert]]: spheres cannot enter a fluid during a run yet");
  refuse("remove", "[[remove]]: spheres cannot leave a fluid during a run yet");
  for (const EventDef& e : scene.events)
    if (e.action == EventDef::Action::kRemoveWall || e.action == EventDef::Action::kAddWall)
      throw input_error(file, e.line, "[[events]]: the fluid's walls cannot be taken out or put back yet");
  if (scene.particles.size() == 0)
    throw input_error(file, 1, "a fluid with no spheres: for water alone write [model] kind = \"sph\" or \"spring-mass\"");
  if (scene.fluid && scene.fluid->settings.solver == models::SphSettings::Solver::kIisph)
    throw input_error(file, line_of(*root.get("sph")), "[sph]: solver = \"iisph\" does not take spheres yet: use \"wcsph\"");
}

}  // namespace

Scene parse_scene(std::string_view text, std::string_view name, const std::string& base_dir, const ShareOf& share) {
  Scene scene;
  scene.source = std::string(name);
  scene.text = std::string(text);
  scene.base_dir = base_dir;
  const std::string_view file = scene.source;
  check_toml_depth(text, file);
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw input_error(file, e.source().begin.line, std::string(e.description()));
  }
  if (const toml::table* model = table(root, "model", file)) {
    Section m(*model, "[model]", file);
    const std::string kind = m.text("kind").value_or("dem");
    if (kind == "sph" || kind == "spring-mass" || kind == "fire" || kind == "vortex") {
      scene.model.kind = kind == "sph"      ? ModelKind::kSph
                         : kind == "fire"   ? ModelKind::kFire
                         : kind == "vortex" ? ModelKind::kVortex
                                            : ModelKind::kSpringMass;
      parse_model_scene(root, scene, base_dir);
      return scene;
    }
    if (kind != "dem")
      m.fail(m.node("kind"), "kind must be \"dem\", \"sph\", \"spring-mass\", \"vortex\" or \"fire\", got \"" + kind + "\"");
    m.check_unknown({"kind"});
  }
  {
    Section top(root, "scene", file);
    top.check_unknown({"simulation", "domain", "materials", "shapes", "particles", "generate", "walls", "output",
                       "model", "broadphase", "parallel", "probes", "render", "insert", "remove", "events", "sph",
                       "spring_mass", "fluid", "soft_bodies", "fire", "emitters", "vortex", "rings", "vortons", "lattices",
                       "passive"});
  }
  scene.probes = parse_probes(root, file);
  scene.render = parse_render(root, file);

  parse_simulation(root, file, scene);
  parse_parallel(root, file, scene);
  parse_domain(root, file, scene.settings);
  parse_broadphase(root, file, scene.settings);
  parse_materials(root, file, scene.settings);
  const ParticleOrigins placed = parse_particles(root, file, base_dir, share, scene);
  std::vector<MeshWall> mesh_walls = parse_walls(root, file, base_dir, scene.settings, scene.walls);
  parse_output(root, file, scene);
  parse_flow(root, file, base_dir, scene);
  assemble_groups(root, file, placed, mesh_walls, scene);
  parse_fluid_group(root, scene);
  parse_fire_group(root, scene, base_dir);
  parse_vortex_group(root, scene, base_dir);
  parse_events(root, file, scene);
  if (scene.fluid || scene.spring_mass) check_fluid_world(root, file, scene);
  if ((scene.fire || scene.vortex) && scene.particles.size() == 0 && scene.inserts.empty())
    throw input_error(file, 1, "[fire] or [vortex] with no spheres: for them alone write [model] kind = \"fire\" or \"vortex\"");
  // A world of spheres and a model: the (empty) bodies' group shares the spheres' clock.
  if ((scene.fluid || scene.spring_mass || scene.fire || scene.vortex) && !scene.is_mesh())
    share_settings(scene.settings, scene.mesh.settings);
  return scene;
}

Scene load_scene(const std::string& path, const ShareOf& share) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), path, std::filesystem::path(path).parent_path().string(), share);
}

namespace {
constexpr std::string_view kRecordName = "cascade_scene.toml";
constexpr std::string_view kRecordHeader = "# cascade: the scene of this run; its file names are relative to: ";
}  // namespace

void write_scene_record(const std::string& dir, const Scene& scene) {
  const std::filesystem::path path = std::filesystem::path(dir) / kRecordName;
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && std::filesystem::equivalent(path, scene.source, ec)) return;
  std::string base = std::filesystem::absolute(scene.base_dir.empty() ? "." : scene.base_dir, ec).lexically_normal().string();
  if (ec || base.find_first_of("\n\r") != std::string::npos) base = ".";
  AtomicFile file(path.string(), true);
  std::fprintf(file.get(), "%s%s\n", kRecordHeader.data(), base.c_str());
  std::fwrite(scene.text.data(), 1, scene.text.size(), file.get());
  file.commit();
}

std::optional<SceneRecord> read_scene_record(const std::string& dir) {
  const std::filesystem::path path = std::filesystem::path(dir) / kRecordName;
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string header;
  std::getline(in, header);
  if (!header.starts_with(kRecordHeader))
    throw Error(path.string() + ": not a scene record of cascade (its first line must be the comment it writes)");
  std::ostringstream text;
  text << in.rdbuf();
  // (a blank first line for the header: an error names the line of the record file)
  return SceneRecord{path.string(), "\n" + text.str(), header.substr(kRecordHeader.size())};
}

}  // namespace cascade
