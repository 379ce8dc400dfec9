#pragma once
// Private to src/io: reading one TOML table of a scene with every key checked off, so that an
// unknown key, a wrong type or a bad value is reported with the file and line.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "cascade/core/math.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"
#include "cascade/geometry/shapes.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "cascade/models/particle_set.hpp"

namespace cascade::scene_detail {


inline std::size_t line_of(const toml::node& n) { return n.source().begin.line; }

// One table of the scene with its name for messages; every key read is checked off, and
// check_unknown() reports the first key that was not expected.
class Section {
 public:
  Section(const toml::table& t, std::string name, std::string_view file)
      : t_(t), name_(std::move(name)), file_(file) {}

  [[noreturn]] void fail(const toml::node& at, const std::string& message) const {
    throw input_error(file_, line_of(at), name_ + ": " + message);
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw input_error(file_, line_of(t_), name_ + ": " + message);
  }

  void check_unknown(std::initializer_list<std::string_view> allowed) const {
    for (const auto& [key, node] : t_) {
      if (std::find(allowed.begin(), allowed.end(), key.str()) == allowed.end()) {
        std::string list;
        for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        throw input_error(file_, key.source().begin.line,
                          name_ + ": unknown key '" + std::string(key.str()) + "' (expected one of: " + list + ")");
      }
    }
  }

  [[nodiscard]] bool has(std::string_view key) const { return t_.contains(key); }
  [[nodiscard]] const toml::node& node(std::string_view key) const { return *t_.get(key); }

  [[nodiscard]] std::optional<double> number(std::string_view key) const {
    const toml::node* n = t_.get(key);
    if (!n) return std::nullopt;
    if (!n->is_number()) fail(*n, "key '" + std::string(key) + "' must be a number");
    const double v = n->value<double>().value();
    if (!std::isfinite(v)) fail(*n, "key '" + std::string(key) + "' must be finite");
    return v;
  }
  [[nodiscard]] double required_number(std::string_view key) const {
    const auto v = number(key);
    if (!v) fail("missing key '" + std::string(key) + "'");
    return *v;
  }
  [[nodiscard]] double positive(std::string_view key) const {
    const double v = required_number(key);
    if (!(v > 0.0)) fail(node(key), "key '" + std::string(key) + "' must be positive");
    return v;
  }
  [[nodiscard]] std::optional<std::int64_t> integer(std::string_view key) const {
    const toml::node* n = t_.get(key);
    if (!n) return std::nullopt;
    if (!n->is_integer()) fail(*n, "key '" + std::string(key) + "' must be an integer");
    return n->value<std::int64_t>().value();
  }
  [[nodiscard]] std::optional<std::uint64_t> count(std::string_view key) const {
    const auto v = integer(key);
    if (v && *v < 0) fail(node(key), "key '" + std::string(key) + "' must be >= 0");
    return v ? std::optional<std::uint64_t>(static_cast<std::uint64_t>(*v)) : std::nullopt;
  }
  /// An integer count within [lo, hi] (checked before any narrowing cast), or nothing.
  [[nodiscard]] std::optional<std::uint64_t> count_in(std::string_view key, std::uint64_t lo, std::uint64_t hi) const {
    const auto v = count(key);
    if (v && (*v < lo || *v > hi))
      fail(node(key), "key '" + std::string(key) + "' must lie in " + std::to_string(lo) + " .. " + std::to_string(hi));
    return v;
  }
  [[nodiscard]] std::optional<std::string> text(std::string_view key) const {
    const toml::node* n = t_.get(key);
    if (!n) return std::nullopt;
    if (!n->is_string()) fail(*n, "key '" + std::string(key) + "' must be a string");
    return std::string(n->value<std::string_view>().value());
  }
  [[nodiscard]] std::optional<bool> flag(std::string_view key) const {
    const toml::node* n = t_.get(key);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) fail(*n, "key '" + std::string(key) + "' must be true or false");
    return n->value<bool>().value();
  }
  [[nodiscard]] std::optional<Vec3> vec3(std::string_view key) const {
    const toml::node* n = t_.get(key);
    if (!n) return std::nullopt;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3 || !std::all_of(a->begin(), a->end(), [](const toml::node& e) { return e.is_number(); }))
      fail(*n, "key '" + std::string(key) + "' must be an array of 3 numbers");
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
      v[i] = (*a)[static_cast<std::size_t>(i)].value<double>().value();
      if (!std::isfinite(v[i])) fail(*n, "key '" + std::string(key) + "' must hold finite numbers");
    }
    return v;
  }
  [[nodiscard]] Vec3 required_vec3(std::string_view key) const {
    const auto v = vec3(key);
    if (!v) fail("missing key '" + std::string(key) + "'");
    return *v;
  }
  [[nodiscard]] std::optional<std::array<double, 4>> quaternion(std::string_view key) const {
    const toml::node* n = t_.get(key);
    if (!n) return std::nullopt;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 4 || !std::all_of(a->begin(), a->end(), [](const toml::node& e) { return e.is_number(); }))
      fail(*n, "key '" + std::string(key) + "' must be a quaternion [w, x, y, z]");
    std::array<double, 4> q;
    double len = 0;
    for (std::size_t i = 0; i < 4; ++i) q[i] = (*a)[i].value<double>().value(), len += q[i] * q[i];
    if (!(len > 0) || !std::isfinite(len)) fail(*n, "key '" + std::string(key) + "' must be a non-zero finite quaternion");
    return q;
  }
  [[nodiscard]] std::size_t line() const { return line_of(t_); }
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  const toml::table& t_;
  std::string name_;
  std::string_view file_;
};

// The index of the section's 'material' in `materials` (-1 when absent and not required).
inline int material_index(const Section& s, const std::vector<Material>& materials, bool required) {
  const auto name = s.text("material");
  if (!name) {
    if (required) s.fail("missing key 'material'");
    return -1;
  }
  for (std::size_t m = 0; m < materials.size(); ++m)
    if (materials[m].name == *name) return static_cast<int>(m);
  s.fail(s.node("material"), "unknown material '" + *name + "'");
}

// A [[walls]] table of type "mesh".
struct MeshWall {
  MeshShape shape;
  int material;
  Vec3 position;
  WallMotion motion;
  std::string name;
  std::size_t line;
};

// Where a particle came from, for overlap messages: its table's line and kind.
struct Origin {
  std::size_t line;
  std::string what;
};

// What the particle tables leave for the assembly: per particle its table (for messages), its
// shape (-1: a sphere), orientation, and whether the sphere overlap check applies (not to
// explicit mesh particles, which may sit closer than their bounding spheres: the mesh system
// checks them exactly).
struct ParticleOrigins {
  std::vector<Origin> tables;           // each particle table once
  std::vector<std::uint32_t> table_of;  // per kept particle, its index in `tables`
  bool any_sphere = false;              // on any process
  std::vector<int> shape_of;
  std::vector<std::array<double, 4>> orientation_of;
  std::vector<bool> sphere_checked;
};

/// A uniformly random rotation (Shoemake 1992).
std::array<double, 4> random_rotation(Random& rng);
/// A [[shapes]] table: a closed mesh from a file or a generator, with its margin.
MeshShape parse_shape(const Section& sh, const std::string& base_dir, std::uint64_t scene_seed,
                      const std::vector<MeshShape>& earlier);
/// [[shapes]], [[particles]] and [[generate]] (src/io/particles_scene.cpp): the shapes and the
/// particles this process keeps (`share_of`) into the scene, and where each came from.
ParticleOrigins parse_particles(const toml::table& root, std::string_view file, const std::string& base_dir,
                                const ShareOf& share_of, Scene& scene);

/// [[walls]] (src/io/walls_scene.cpp): planes and boxes into the settings, every table's name
/// into `refs`; the mesh walls returned (they become fixed bodies when the groups are assembled).
std::vector<MeshWall> parse_walls(const toml::table& root, std::string_view file, const std::string& base_dir,
                                  DemSettings& st, std::vector<WallRef>& refs);
/// Whether a wall's motion needs more than a constant velocity (which RigidBodies holds itself).
bool beyond_constant_velocity(const WallMotion& m);

/// [[insert]] and [[remove]] (src/io/flow_scene.cpp): into scene.inserts and scene.removes.
void parse_flow(const toml::table& root, std::string_view file, const std::string& base_dir, Scene& scene);
/// [[events]] (src/io/flow_scene.cpp), once the groups are assembled: into scene.events (a
/// change of a mesh wall's motion goes into its schedule).
void parse_events(const toml::table& root, std::string_view file, Scene& scene);

// The array of tables under `key` (absent: empty); anything else is an error.
inline std::vector<const toml::table*> tables(const toml::table& root, std::string_view key,
                                       std::string_view file) {
  std::vector<const toml::table*> out;
  const toml::node* n = root.get(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    throw input_error(file, line_of(*n), "'" + std::string(key) + "' must be written as [[" + std::string(key) + "]] tables");
  for (const toml::node& e : *a) out.push_back(e.as_table());
  return out;
}

inline const toml::table* table(const toml::table& root, std::string_view key, std::string_view file) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) throw input_error(file, line_of(*n), "'" + std::string(key) + "' must be a [" + std::string(key) + "] table");
  return n->as_table();
}


/// The mesh named by the table's `file` (relative to base_dir; STL or OBJ), scaled by its
/// optional `scale`; errors name the table's line.
inline geometry::TriangleMesh mesh_file(const Section& s, const std::string& base_dir) {
  const auto name = s.text("file");
  if (!name) s.fail("missing key 'file' (an STL or OBJ mesh)");
  const std::filesystem::path f = *name;
  geometry::TriangleMesh mesh;
  try {
    mesh = geometry::read_mesh((f.is_absolute() ? f : std::filesystem::path(base_dir) / f).string());
  } catch (const Error& e) {
    s.fail(s.node("file"), e.what());
  }
  const double scale = s.has("scale") ? s.positive("scale") : 1.0;
  for (auto& v : mesh.vertices)
    for (double& c : v) c *= scale;
  return mesh;
}

/// The planes of a [[walls]] table of type "plane" (point, normal: made unit) or "box" (min,
/// max: its six inner faces), labelled "wall at line N" (and the face).
inline std::vector<Wall> wall_planes(const Section& w, const std::string& type) {
  const std::string label = "wall at line " + std::to_string(w.line());
  std::vector<Wall> planes;
  if (type == "plane") {
    Vec3 n = w.required_vec3("normal");
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0)) w.fail(w.node("normal"), "the normal must not be zero");
    for (double& c : n) c /= len;
    planes.push_back(Wall{w.required_vec3("point"), n, -1, label});
  } else {
    const Vec3 lo = w.required_vec3("min"), hi = w.required_vec3("max");
    for (int a = 0; a < 3; ++a)
      if (!(hi[a] > lo[a])) w.fail(w.node("max"), "max must be greater than min on every axis");
    static const char* kFace[6] = {"x-min", "x-max", "y-min", "y-max", "z-min", "z-max"};
    for (int a = 0; a < 3; ++a) {
      Vec3 n{0, 0, 0};
      n[a] = 1.0;
      planes.push_back(Wall{lo, n, -1, label + " " + kFace[2 * a]});
      n[a] = -1.0;
      planes.push_back(Wall{hi, n, -1, label + " " + kFace[2 * a + 1]});
    }
  }
  return planes;
}

/// Refuses, before toml++ parses it (it recurses once per level and once per part of a dotted
/// key, without a limit: 50,000 parts overflow the stack), a text whose brackets nest deeper
/// than kMaxTomlDepth or whose keys have more than kMaxTomlDepth parts; no sane scene comes
/// near either. Strings and comments are skipped as TOML defines them.
inline constexpr int kMaxTomlDepth = 64;
inline void check_toml_depth(std::string_view text, std::string_view file) {
  std::size_t line = 1;
  std::vector<char> open;  // the brackets open now: '[' or '{'
  bool key = true;         // reading a key (a line's start, after '{' or ',' in an inline table)
  int parts = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      if (open.empty()) key = true, parts = 1;
    } else if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      const std::string_view triple = c == '"' ? "\"\"\"" : "\'\'\'";
      const std::string_view delim = text.substr(i, 3) == triple ? triple : text.substr(i, 1);
      for (i += delim.size(); i < text.size() && text.substr(i, delim.size()) != delim; ++i) {
        if (c == '"' && text[i] == '\\' && i + 1 < text.size()) ++i;  // the escaped character
        if (text[i] == '\n') ++line;
      }
      i += delim.size() - 1;  // on the closing quote (or past the end: an unterminated string, toml++'s to report)
    } else if (c == '[' || c == '{') {
      open.push_back(c);
      if (open.size() > std::size_t(kMaxTomlDepth))
        throw input_error(file, line, "brackets nested deeper than " + std::to_string(kMaxTomlDepth) + " levels");
      if (c == '{') key = true, parts = 1;
    } else if (c == ']' || c == '}') {
      if (!open.empty()) open.pop_back();
    } else if (c == ',' && !open.empty() && open.back() == '{') {
      key = true, parts = 1;
    } else if (c == '=') {
      key = false;
    } else if (c == '.' && key && ++parts > kMaxTomlDepth) {
      throw input_error(file, line, "a key of more than " + std::to_string(kMaxTomlDepth) + " dotted parts");
    }
  }
}

/// The keys of an [output] table every kind of scene has (the caller checks for unknown keys).
inline void read_output(const Section& o, OutputSettings& out) {
  out.dir = o.text("dir").value_or("out");
  if (out.dir.empty()) o.fail(o.node("dir"), "key 'dir' must not be empty");
  if (const auto every = o.count("every")) {
    if (*every == 0) o.fail(o.node("every"), "key 'every' must be >= 1 (leave it out for about 100 frames a run)");
    out.every = *every;
  }
  if (const auto rows = o.count("stats_every")) {
    if (*rows == 0) o.fail(o.node("stats_every"), "key 'stats_every' must be >= 1 (leave it out for a row at each frame only)");
    out.stats_every = *rows;
  }
  if (const auto format = o.text("format")) {
    if (*format == "binary") out.format = VtkFormat::binary;
    else if (*format == "ascii") out.format = VtkFormat::ascii;
    else o.fail(o.node("format"), "format \"" + format->substr(0, 40) + "\" is not one of: binary, ascii");
  }
  out.checkpoint_every = o.count("checkpoint_every").value_or(0);
  out.keep_checkpoints = o.count("keep_checkpoints").value_or(out.keep_checkpoints);
}

/// The most steps a run may ask for: 10^12 (a month at a microsecond a step); more is a mistake
/// (a duration in ms read as s, a dt of 1e-30), not a run to start.
inline constexpr std::uint64_t kMaxSteps = 1'000'000'000'000ull;

/// [simulation] `steps`, or `duration` / dt rounded; either, not both, at most kMaxSteps.
inline std::uint64_t simulation_steps(const Section& s, double dt) {
  if (s.has("steps") && s.has("duration")) s.fail(s.node("duration"), "give either 'steps' or 'duration', not both");
  if (const auto steps = s.count("steps")) {
    if (*steps > kMaxSteps) s.fail(s.node("steps"), "steps " + std::to_string(*steps) + " is above the limit of 10^12");
    return *steps;
  }
  if (!s.has("duration")) s.fail("missing key 'steps' (or 'duration')");
  const double n = std::round(s.positive("duration") / dt);
  if (!(n <= static_cast<double>(kMaxSteps))) {
    char steps[32];
    std::snprintf(steps, sizeof steps, "%.3g", n);
    s.fail(s.node("duration"), std::string("duration / dt is ") + steps + " steps, above the limit of 10^12");
  }
  return static_cast<std::uint64_t>(n);
}

/// [simulation] `device`: "cpu" (the default) or "gpu" (docs/gpu.md says where a GPU can run).
inline Device simulation_device(const Section& s) {
  const auto name = s.text("device");
  if (!name) return Device::cpu;
  const auto d = parse_device(*name);
  if (!d) s.fail(s.node("device"), "device \"" + name->substr(0, 40) + "\" is not one of: cpu, gpu");
  return *d;
}

/// A [domain]-like table's box: `min` < `max` on every axis.
inline Box box_of(const Section& s) {
  Box b{s.required_vec3("min"), s.required_vec3("max")};
  for (int a = 0; a < 3; ++a)
    if (!(b.max[a] > b.min[a])) s.fail(s.node("max"), "max must be greater than min on every axis");
  return b;
}

}  // namespace cascade::scene_detail
