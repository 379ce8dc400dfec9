// Scene files: [[shapes]], [[particles]] and [[generate]] — the particle tables, placed by the
// scene builder's generators (dem/generators.hpp), this process's share kept, and no two
// spheres overlapping at the start.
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
#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/generators.hpp"
#include "cascade/geometry/shapes.hpp"
#include "cascade/grid/neighbor_pairs.hpp"
#include "scene_section.hpp"

namespace cascade::scene_detail {

/// A uniformly random rotation (Shoemake 1992).
std::array<double, 4> random_rotation(Random& rng) {
  const double u1 = rng.uniform(), u2 = 2 * std::numbers::pi * rng.uniform(), u3 = 2 * std::numbers::pi * rng.uniform();
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return {a * std::sin(u2), a * std::cos(u2), b * std::sin(u3), b * std::cos(u3)};
}

/// A [[shapes]] table: a closed mesh from a file or a generator, with its margin.
MeshShape parse_shape(const Section& sh, const std::string& base_dir, std::uint64_t scene_seed,
                      const std::vector<MeshShape>& earlier) {
  sh.check_unknown({"name", "margin", "file", "scale", "generator", "level", "radius", "size", "points", "seed"});
  const std::string name = sh.text("name").value_or("");
  if (name.empty()) sh.fail("missing key 'name'");
  for (const MeshShape& e : earlier)
    if (e.name == name) sh.fail(sh.node("name"), "shape '" + name + "' is defined twice");
  const double margin = sh.positive("margin");
  geometry::TriangleMesh mesh;
  const bool from_file = sh.has("file"), generated = sh.has("generator");
  if (from_file == generated) sh.fail("give either 'file' or 'generator'");
  if (from_file) mesh = mesh_file(sh, base_dir);  // its errors name the file and the line already
  try {
    if (!from_file) {
      const std::string g = *sh.text("generator");
      if (g == "icosphere") {
        mesh = geometry::icosphere(static_cast<int>(sh.count_in("level", 0, 8).value_or(2)), sh.positive("radius"));
      } else if (g == "box") {
        const Vec3 size = sh.required_vec3("size");
        mesh = geometry::box({0.5 * size[0], 0.5 * size[1], 0.5 * size[2]});
      } else if (g == "granulate") {
        mesh = geometry::granulate(static_cast<int>(sh.count_in("points", 4, geometry::kMaxGranulatePoints).value_or(12)),
                                   sh.positive("radius"),
                                   sh.count("seed").value_or(scene_seed));
      } else {
        sh.fail(sh.node("generator"), "generator must be \"icosphere\", \"box\" or \"granulate\", got \"" + g + "\"");
      }
    }
    return MeshShape::particle(name, mesh, margin);
  } catch (const Error& e) {
    sh.fail(e.what());
  }
}

// [[shapes]], [[particles]] and [[generate]] (the generators are the scene builder's:
// dem/generators.hpp), and no two spheres overlapping at the start.
ParticleOrigins parse_particles(const toml::table& root, std::string_view file, const std::string& base_dir,
                                const ShareOf& share_of, Scene& scene) {
  DemSettings& st = scene.settings;
  ParticleOrigins placed;
  std::vector<int>& shape_of = placed.shape_of;
  std::vector<std::array<double, 4>>& orientation_of = placed.orientation_of;
  std::vector<bool>& sphere_checked = placed.sphere_checked;
  std::vector<MeshShape>& shapes = scene.mesh.shapes;
  for (const toml::table* t : tables(root, "shapes", file))
    shapes.push_back(parse_shape(Section(*t, "[[shapes]]", file), base_dir, scene.seed, shapes));
  auto shape_index = [&](const Section& sec) -> int {
    const auto n = sec.text("shape");
    if (!n) return -1;
    if (sec.has("radius") || sec.has("radius_min") || sec.has("radius_max"))
      sec.fail(sec.node("shape"), "give either 'shape' or a radius, not both");
    for (std::size_t i = 0; i < shapes.size(); ++i)
      if (shapes[i].name == *n) return static_cast<int>(i);
    sec.fail(sec.node("shape"), "unknown shape '" + *n + "'");
  };

  Particles& p = scene.particles;
  // With several processes each keeps its share (SceneShare), and of the others those near its
  // box (`near`: position, radius, id, table) for the overlap check; `everywhere` holds every
  // sphere's position and radius only while a random packing that must avoid them is to come.
  const std::optional<SceneShare> share = share_of && shapes.empty() ? share_of(scene) : std::nullopt;
  const bool exchanging = share && share->exchange;  // random packings built near the box only
  struct Near {
    std::vector<double> x, y, z, r;
    std::vector<std::uint32_t> id, table;
  } near;
  struct Everywhere {
    std::vector<double> x, y, z, r;
  } everywhere;
  const toml::array* generate_tables = root["generate"].as_array();
  std::size_t random_tables_left = 0;
  if (share && !exchanging && generate_tables)
    for (const toml::node& g : *generate_tables)
      if (const toml::table* t = g.as_table(); t && t->get("kind") && t->get("kind")->value_or(std::string()) == "random")
        ++random_tables_left;
  std::uint64_t next_id = 0;
  double radius_bound = 0;  // no sphere so far is larger: the same on every process
  auto near_box = [&](Vec3 pos, double r) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double out = std::max({share->box.min[a] - pos[a], pos[a] - share->box.max[a], 0.0});
      d2 += out * out;
    }
    return d2 < 4.0 * r * r;
  };
  // Per particle: its shape (-1: a sphere), orientation, and whether the sphere overlap check
  // applies (not to explicit mesh particles, which may sit closer than their bounding
  // spheres: the mesh system checks them exactly).
  auto add_as = [&](std::uint64_t place, const Section& sec, const toml::node& at, double r, int mat, Vec3 pos, Vec3 vel,
                    Vec3 spin) {
    for (int a = 0; a < 3; ++a)
      if (!st.periodic[a] && (pos[a] - r < st.domain.min[a] || pos[a] + r > st.domain.max[a]))
        sec.fail(at, "particle " + std::to_string(place) + " at (" + std::to_string(pos[0]) + ", " +
                         std::to_string(pos[1]) + ", " + std::to_string(pos[2]) + ") with radius " +
                         std::to_string(r) + " does not fit inside the domain");
    if (place >= 0x80000000u) sec.fail(at, "more than 2^31 - 1 particles");
    const auto id = static_cast<std::uint32_t>(place);
    if (placed.tables.empty() || placed.tables.back().line != line_of(at)) placed.tables.push_back({line_of(at), sec.name()});
    const auto table = static_cast<std::uint32_t>(placed.tables.size() - 1);
    if (random_tables_left > 0) {
      everywhere.x.push_back(pos[0]), everywhere.y.push_back(pos[1]), everywhere.z.push_back(pos[2]);
      everywhere.r.push_back(r);
    }
    if (share && !share->owns(pos)) {
      if (near_box(pos, r)) {
        near.x.push_back(pos[0]), near.y.push_back(pos[1]), near.z.push_back(pos[2]), near.r.push_back(r);
        near.id.push_back(id), near.table.push_back(table);
      }
      return;
    }
    p.add(id, r, st.materials[static_cast<std::size_t>(mat)], mat, pos, vel, spin);
    placed.table_of.push_back(table);
    shape_of.push_back(-1);
    orientation_of.push_back({1, 0, 0, 0});
    sphere_checked.push_back(true);
  };
  auto add = [&](const Section& sec, const toml::node& at, double r, int mat, Vec3 pos, Vec3 vel, Vec3 spin) {
    add_as(next_id++, sec, at, r, mat, pos, vel, spin);
  };

  // [[particles]]
  for (const toml::table* t : tables(root, "particles", file)) {
    Section q(*t, "[[particles]]", file);
    q.check_unknown({"material", "radius", "shape", "orientation", "position", "velocity", "angular_velocity"});
    const int mat = material_index(q, st.materials, true);
    const int shape = shape_index(q);
    if (shape < 0 && q.has("orientation")) q.fail(q.node("orientation"), "'orientation' needs a 'shape'");
    const double r = shape >= 0 ? shapes[static_cast<std::size_t>(shape)].radius : q.positive("radius");
    add(q, *t, r, mat, q.required_vec3("position"), q.vec3("velocity").value_or(Vec3{0, 0, 0}),
        q.vec3("angular_velocity").value_or(Vec3{0, 0, 0}));
    radius_bound = std::max(radius_bound, r);
    if (shape >= 0) {
      shape_of.back() = shape;
      orientation_of.back() = q.quaternion("orientation").value_or(std::array<double, 4>{1, 0, 0, 0});
      sphere_checked.back() = false;
    }
  }

  // [[generate]]
  for (const toml::table* t : tables(root, "generate", file)) {
    Section g(*t, "[[generate]]", file);
    g.check_unknown({"kind", "material", "radius", "radius_min", "radius_max", "distribution", "region_min",
                     "region_max", "spacing", "count", "velocity", "seed", "shape", "random_orientation"});
    const std::string kind = g.text("kind").value_or("");
    if (kind != "lattice" && kind != "random")
      g.fail(g.has("kind") ? g.node("kind") : *t, "key 'kind' must be \"lattice\" or \"random\"");
    const int mat = material_index(g, st.materials, true);
    double r_min, r_max;
    const int shape = shape_index(g);
    const std::size_t first_generated = p.size();
    if (shape >= 0) {  // placed by bounding sphere (radius + margin): never overlapping
      const MeshShape& sh = shapes[static_cast<std::size_t>(shape)];
      r_min = r_max = sh.radius + sh.margin;
    } else if (g.has("radius")) {
      if (g.has("radius_min") || g.has("radius_max")) g.fail(g.node("radius"), "give either 'radius' or 'radius_min' and 'radius_max'");
      r_min = r_max = g.positive("radius");
    } else {
      r_min = g.positive("radius_min");
      r_max = g.positive("radius_max");
      if (r_max < r_min) g.fail(g.node("radius_max"), "radius_max must be >= radius_min");
    }
    const std::string distribution = g.text("distribution").value_or("uniform");
    if (distribution != "uniform" && distribution != "lognormal")
      g.fail(g.node("distribution"), "distribution must be \"uniform\" or \"lognormal\"");
    const Vec3 lo = g.required_vec3("region_min"), hi = g.required_vec3("region_max");
    for (int a = 0; a < 3; ++a)
      if (!(hi[a] > lo[a])) g.fail(g.node("region_max"), "region_max must be greater than region_min on every axis");
    const Vec3 vel = g.vec3("velocity").value_or(Vec3{0, 0, 0});
    const std::uint64_t first_id = next_id;
    Random rng(g.count("seed").value_or(scene.seed) * 0x9E3779B97F4A7C15ull + first_id);
    const RadiusDef radius{r_min, r_max, distribution == "lognormal", {}};
    try {
      if (kind == "lattice") {
        if (g.has("count")) g.fail(g.node("count"), "a lattice takes 'spacing', not 'count'");
        // Streamed: a process that builds its share never holds the whole lattice.
        for_each_lattice_sphere({{lo, hi}, g.positive("spacing"), radius}, rng,
                                [&](Vec3 c, double r) { add(g, *t, r, mat, c, vel, {0, 0, 0}); });
      } else {
        if (g.has("spacing")) g.fail(g.node("spacing"), "random placement takes 'count', not 'spacing'");
        const auto wanted = g.count("count");
        if (!wanted) g.fail("missing key 'count'");
        // By tiles: under mpirun each process fills the tiles of its box and receives its
        // neighbours' (this process's spheres so far go to those near them first); a share
        // without the exchange draws the whole packing and keeps its part.
        const ExistingSpheres before = share && !exchanging ? ExistingSpheres{everywhere.x, everywhere.y, everywhere.z, everywhere.r}
                                                            : ExistingSpheres{p.x, p.y, p.z, p.radius};
        const TileShare tiles{exchanging ? share->owns : nullptr, exchanging ? share->exchange : nullptr};
        const TiledSpheres made = generate_tiled_packing(
            {{lo, hi}, *wanted, radius, g.count("seed").value_or(scene.seed) * 0x9E3779B97F4A7C15ull + first_id, radius_bound},
            before, exchanging ? &tiles : nullptr);
        if (random_tables_left > 0 && --random_tables_left == 0) everywhere = {};
        std::vector<std::size_t> order(made.place.size());
        for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
        std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return made.place[a] < made.place[b]; });
        for (const std::size_t k : order) add_as(first_id + made.place[k], g, *t, made.radius[k], mat, made.centre[k], vel, {0, 0, 0});
        next_id = first_id + *wanted;
      }
    } catch (const GenerateError& e) {
      if (e.key().empty()) g.fail(e.what());
      g.fail(g.node(e.key()), e.what());
    }
    radius_bound = std::max(radius_bound, r_max);
    if (shape >= 0) {
      const bool turn = g.flag("random_orientation").value_or(true);
      Random spin_rng(g.count("seed").value_or(scene.seed) * 0xD1B54A32D192ED03ull + first_generated);
      for (std::size_t i = first_generated; i < p.size(); ++i) {
        shape_of[i] = shape;
        if (turn) orientation_of[i] = random_rotation(spin_rng);
      }
    } else if (g.has("random_orientation")) {
      g.fail(g.node("random_orientation"), "'random_orientation' needs a 'shape'");
    }
  }
  if (next_id == 0 && !root.contains("insert"))
    throw input_error(file, 1, "no particles: add [[particles]], [[generate]] or [[insert]] tables");
  scene.sphere_count = next_id;  // for now: assemble_groups moves mesh particles out
  placed.any_sphere = share ? next_id > 0 : std::any_of(shape_of.begin(), shape_of.end(), [](int k) { return k < 0; });

  // No two particles may overlap at the start (generated sets are checked against each other
  // and against explicit particles; across periodic boundaries this check is not made). With a
  // share: those it keeps, with each other and with the others near its box. Two that overlap
  // are within twice the larger radius of each other, so the process that keeps the smaller
  // one holds the larger among its near ones.
  {
    NeighborQuery q;
    std::vector<double> x(p.x.begin(), p.x.end()), y(p.y.begin(), p.y.end()), z(p.z.begin(), p.z.end()),
        r(p.radius.begin(), p.radius.end());
    std::vector<std::uint32_t> id(p.id.begin(), p.id.end()), table(placed.table_of);
    std::vector<bool> checked(sphere_checked);
    const std::size_t kept = x.size();
    x.insert(x.end(), near.x.begin(), near.x.end()), y.insert(y.end(), near.y.begin(), near.y.end());
    z.insert(z.end(), near.z.begin(), near.z.end()), r.insert(r.end(), near.r.begin(), near.r.end());
    id.insert(id.end(), near.id.begin(), near.id.end()), table.insert(table.end(), near.table.begin(), near.table.end());
    checked.resize(x.size(), true);
    std::optional<std::pair<std::uint32_t, std::uint32_t>> first;  // the pair of lowest ids: the same on every process
    for (const IdPair& pair : neighbor_pairs(x, y, z, r, q)) {
      const auto [a, b] = pair;
      if (!checked[a] || !checked[b] || (a >= kept && b >= kept)) continue;
      const double dx = x[b] - x[a], dy = y[b] - y[a], dz = z[b] - z[a];
      if (dx * dx + dy * dy + dz * dz < (r[a] + r[b]) * (r[a] + r[b])) {
        const auto lo = std::min(id[a], id[b]), hi = std::max(id[a], id[b]);
        if (!first || std::pair{hi, lo} < std::pair{first->second, first->first}) first = {lo, hi};
      }
    }
    if (first) {
      auto at = [&](std::uint32_t pid) {
        return static_cast<std::size_t>(std::find(id.begin(), id.end(), pid) - id.begin());
      };
      const Origin& oa = placed.tables[table[at(first->first)]];
      const Origin& ob = placed.tables[table[at(first->second)]];
      throw input_error(file, ob.line,
                        ob.what + ": particle " + std::to_string(first->second) + " overlaps particle " +
                            std::to_string(first->first) + " (" + oa.what + ", line " + std::to_string(oa.line) + ")");
    }
  }

  return placed;
}

}  // namespace cascade::scene_detail
