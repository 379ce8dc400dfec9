#include "model_scene.hpp"

#include <cctype>
#include <cmath>
#include <numbers>
#include <functional>
#include <map>
#include <string>

#include <filesystem>

#include "cascade/geometry/shapes.hpp"
#include "scene_section.hpp"

namespace cascade::scene_detail {

std::vector<models::Probe> parse_probes(const toml::table& root, std::string_view file) {
  std::vector<models::Probe> probes;
  for (const toml::table* t : tables(root, "probes", file)) {
    Section s(*t, "[[probes]]", file);
    s.check_unknown({"name", "kind", "axis", "region_min", "region_max"});
    models::Probe p;
    p.name = s.text("name").value_or("");
    if (p.name.empty()) s.fail("missing key 'name'");
    for (char c : p.name)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
        s.fail(s.node("name"), "a probe name may hold letters, digits, '_' and '-' only (it is a CSV column)");
    for (const models::Probe& q : probes)
      if (q.name == p.name) s.fail(s.node("name"), "probe '" + p.name + "' is defined twice");
    const std::string kind = s.text("kind").value_or("");
    if (kind == "max") p.kind = models::ProbeKind::kMax;
    else if (kind == "min") p.kind = models::ProbeKind::kMin;
    else if (kind == "centroid") p.kind = models::ProbeKind::kCentroid;
    else if (kind == "count") p.kind = models::ProbeKind::kCount;
    else if (kind == "energy") p.kind = models::ProbeKind::kEnergy;
    else s.fail(s.has("kind") ? s.node("kind") : *t, "kind must be \"max\", \"min\", \"centroid\", \"count\" or \"energy\"");
    const bool needs_axis = p.kind == models::ProbeKind::kMax || p.kind == models::ProbeKind::kMin;
    if (const auto axis = s.text("axis")) {
      if (!needs_axis) s.fail(s.node("axis"), "only max and min probes take an 'axis'");
      if (*axis == "x") p.axis = 0;
      else if (*axis == "y") p.axis = 1;
      else if (*axis == "z") p.axis = 2;
      else s.fail(s.node("axis"), "axis must be \"x\", \"y\" or \"z\"");
    } else if (needs_axis) {
      s.fail("a " + kind + " probe needs 'axis'");
    }
    if (s.has("region_min") != s.has("region_max")) s.fail("give both 'region_min' and 'region_max', or neither");
    if (s.has("region_min")) {
      Box b{s.required_vec3("region_min"), s.required_vec3("region_max")};
      for (int a = 0; a < 3; ++a)
        if (!(b.max[a] > b.min[a])) s.fail(s.node("region_max"), "region_max must be greater than region_min on every axis");
      p.region = b;
    }
    probes.push_back(std::move(p));
  }
  return probes;
}

RenderSettings parse_render(const toml::table& root, std::string_view file) {
  RenderSettings r;
  const toml::table* t = table(root, "render", file);
  if (!t) return r;
  Section s(*t, "[render]", file);
  s.check_unknown({"size", "frames", "camera", "fov", "style", "color"});
  r.enabled = true;
  if (s.has("size")) {
    const toml::array* a = s.node("size").as_array();
    if (!a || a->size() != 2 || !(*a)[0].is_integer() || !(*a)[1].is_integer())
      s.fail(s.node("size"), "size must be [width, height] in pixels");
    const std::int64_t w = (*a)[0].value<std::int64_t>().value(), h = (*a)[1].value<std::int64_t>().value();
    if (w < 1 || h < 1 || w > 16384 || h > 16384)  // checked in 64 bits, before the narrowing
      s.fail(s.node("size"), "width and height must lie in 1 .. 16384");
    r.width = static_cast<int>(w), r.height = static_cast<int>(h);
  }
  const std::string frames = s.text("frames").value_or("last");
  if (frames != "last" && frames != "all") s.fail(s.node("frames"), "frames must be \"last\" or \"all\"");
  r.all_frames = frames == "all";
  if (s.has("camera")) {
    const toml::array* a = s.node("camera").as_array();
    if (!a || a->size() != 6 || !std::all_of(a->begin(), a->end(), [](const toml::node& e) { return e.is_number(); }))
      s.fail(s.node("camera"), "camera must be [ex, ey, ez, tx, ty, tz]: the eye and the point looked at");
    std::array<double, 6> c;
    for (std::size_t i = 0; i < 6; ++i) c[i] = (*a)[i].value<double>().value();
    r.camera = c;
  }
  if (const auto f = s.number("fov")) {
    if (!(*f > 1 && *f < 170)) s.fail(s.node("fov"), "fov must lie in 1 .. 170 degrees");
    r.fov_degrees = *f;
  }
  r.color = s.text("color").value_or("material");
  if (r.color.empty()) s.fail(s.node("color"), "color must name a field (material, id, velocity, stress, ...)");
  r.style = s.text("style").value_or("auto");
  if (r.style != "auto" && r.style != "spheres" && r.style != "mesh" && r.style != "fire" && r.style != "water")
    s.fail(s.node("style"), "style must be \"auto\", \"spheres\", \"mesh\", \"fire\" or \"water\"");
  return r;
}


// The SPH fluid's keys: [model] of an SPH scene (with `kind`), [sph] of a sphere scene with a
// fluid (docs/world.md).
void sph_keys(const Section& m, models::SphSettings& ss, bool with_kind) {
  if (with_kind)
    m.check_unknown({"kind", "spacing", "rest_density", "kernel_width", "sound_speed", "viscosity", "gravity_ramp", "solver",
                     "max_density_tolerance", "relaxation", "density_tolerance", "max_iterations"});
  else
    m.check_unknown({"spacing", "rest_density", "kernel_width", "sound_speed", "viscosity", "gravity_ramp", "solver",
                     "max_density_tolerance", "relaxation", "density_tolerance", "max_iterations"});
  ss.spacing = m.positive("spacing");
  if (m.has("rest_density")) ss.rest_density = m.positive("rest_density");
  if (m.has("kernel_width")) ss.kernel_width = m.positive("kernel_width");
  if (m.has("sound_speed")) ss.sound_speed = m.positive("sound_speed");
  if (const auto v = m.number("viscosity")) {
    if (*v < 0) m.fail(m.node("viscosity"), "viscosity must be >= 0");
    ss.viscosity = *v;
  }
  if (const auto v = m.number("gravity_ramp")) {
    if (*v < 0) m.fail(m.node("gravity_ramp"), "gravity_ramp must be >= 0");
    ss.gravity_ramp = *v;
  }
  const std::string solver = m.text("solver").value_or("wcsph");
  if (solver == "iisph") ss.solver = models::SphSettings::Solver::kIisph;
  else if (solver != "wcsph")
    m.fail(m.node("solver"), "solver must be \"wcsph\" (weakly compressible) or \"iisph\" (implicit incompressible), got \"" + solver + "\"");
  if (const auto r = m.number("relaxation")) {
    if (!(*r > 0 && *r <= 1)) m.fail(m.node("relaxation"), "relaxation must lie in (0, 1]");
    ss.relaxation = *r;
  }
  if (m.has("density_tolerance")) ss.density_tolerance = m.positive("density_tolerance");
  if (m.has("max_density_tolerance")) ss.max_density_tolerance = m.positive("max_density_tolerance");
  if (const auto c = m.count("max_iterations")) {
    if (*c < 1 || *c > 100000) m.fail(m.node("max_iterations"), "max_iterations must lie in 1 .. 100000");
    ss.max_iterations = static_cast<int>(*c);
  }
}

// The spring-mass keys: [model] of a spring-mass scene (with `kind`), [spring_mass] of a sphere
// scene with spring-mass particles (docs/world.md).
void spring_mass_keys(const Section& m, models::SpringMassSettings& sm, bool with_kind) {
  if (with_kind)
    m.check_unknown({"kind", "radius", "density", "spring", "damping", "shear", "attraction", "bond_stiffness",
                     "bond_damping"});
  else
    m.check_unknown({"radius", "density", "spring", "damping", "shear", "attraction", "bond_stiffness", "bond_damping"});
  sm.radius = m.positive("radius");
  if (m.has("density")) sm.density = m.positive("density");
  sm.spring = m.positive("spring");
  auto non_negative = [&](std::string_view key, double& out) {
    if (const auto v = m.number(key)) {
      if (*v < 0) m.fail(m.node(key), "key '" + std::string(key) + "' must be >= 0");
      out = *v;
    }
  };
  non_negative("damping", sm.damping);
  non_negative("shear", sm.shear);
  non_negative("attraction", sm.attraction);
  non_negative("bond_stiffness", sm.bond_stiffness);
  non_negative("bond_damping", sm.bond_damping);
}


Block parse_block(const Section& s, bool spin) {
  Block b{s.required_vec3("min"), s.required_vec3("max"), s.vec3("velocity").value_or(Vec3{0, 0, 0}),
          spin ? s.vec3("angular_velocity").value_or(Vec3{0, 0, 0}) : Vec3{0, 0, 0}, s.line(), s.name()};
  for (int a = 0; a < 3; ++a)
    if (!(b.max[a] > b.min[a])) s.fail(s.node("max"), "max must be greater than min on every axis");
  return b;
}

void LatticeBlocks::fill(const Block& b, bool bonded) {
  for (const Block& other : blocks) {
    bool overlap = true;
    for (int a = 0; a < 3; ++a) overlap = overlap && b.min[a] < other.max[a] && other.min[a] < b.max[a];
    if (overlap)
      throw input_error(file, b.line, b.what + ": the block overlaps the block at line " + std::to_string(other.line));
  }
  // Counted in double and checked before any becomes an integer: a huge block's count does
  // not fit one (the fuzzer's find).
  double cells[3];
  for (int a = 0; a < 3; ++a) cells[a] = std::floor((b.max[a] - b.min[a]) / dx + 1e-9);
  if (!(cells[0] >= 1 && cells[1] >= 1 && cells[2] >= 1))
    throw input_error(file, b.line, b.what + ": the block is thinner than one particle spacing (" + std::to_string(dx) + " m)");
  if (!(cells[0] * cells[1] * cells[2] + double(p.size()) <= 2e9))
    throw input_error(file, b.line, b.what + ": more than 2e9 particles");
  const long count[3] = {static_cast<long>(cells[0]), static_cast<long>(cells[1]), static_cast<long>(cells[2])};
  const Vec3 centre{0.5 * (b.min[0] + b.max[0]), 0.5 * (b.min[1] + b.max[1]), 0.5 * (b.min[2] + b.max[2])};
  const std::size_t first = p.size();
  for (long k = 0; k < count[2]; ++k)
    for (long j = 0; j < count[1]; ++j)
      for (long i = 0; i < count[0]; ++i) {
        const Vec3 x{b.min[0] + (double(i) + 0.5) * dx, b.min[1] + (double(j) + 0.5) * dx, b.min[2] + (double(k) + 0.5) * dx};
        for (int a = 0; a < 3; ++a)
          if (!(x[a] >= box.min[a] && x[a] <= box.max[a]))
            throw input_error(file, b.line, b.what + ": the block reaches outside the domain");
        for (const Wall& w : walls)
          if (dot({x[0] - w.point[0], x[1] - w.point[1], x[2] - w.point[2]}, w.normal) < 0)
            throw input_error(file, b.line, b.what + ": the block reaches behind the " + w.label);
        if (taken && taken(x)) continue;
        const Vec3 r{x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]};
        const Vec3 v{b.velocity[0] + b.spin[1] * r[2] - b.spin[2] * r[1], b.velocity[1] + b.spin[2] * r[0] - b.spin[0] * r[2],
                     b.velocity[2] + b.spin[0] * r[1] - b.spin[1] * r[0]};
        p.add(static_cast<std::uint32_t>(p.size()), x, v);
      }
  if (bonded) {
    // Springs to the lattice neighbours along faces, edges and body diagonals: a cube that
    // resists shear as well as stretch.
    auto index = [&](long i, long j, long k) { return static_cast<std::uint32_t>(first + std::size_t(i + count[0] * (j + count[1] * k))); };
    for (long k = 0; k < count[2]; ++k)
      for (long j = 0; j < count[1]; ++j)
        for (long i = 0; i < count[0]; ++i)
          for (long c = 0; c <= 1; ++c)
            for (long bb = -1; bb <= 1; ++bb)
              for (long a = -1; a <= 1; ++a) {
                // Each neighbour once: the 13 offsets that come after (0, 0, 0) in lexicographic order.
                if (c == 0 && (bb < 0 || (bb == 0 && a <= 0))) continue;
                const long ii = i + a, jj = j + bb, kk = k + c;
                if (ii < 0 || jj < 0 || ii >= count[0] || jj >= count[1] || kk >= count[2]) continue;
                bonds->push_back({index(i, j, k), index(ii, jj, kk), dx * std::sqrt(double(a * a + bb * bb + c * c))});
              }
  }
  blocks.push_back(b);
}

namespace {


void parse_output(const toml::table& root, Scene& scene) {
  if (const toml::table* out = table(root, "output", scene.source)) {
    Section o(*out, "[output]", scene.source);
    o.check_unknown({"dir", "every", "stats_every", "checkpoint_every", "keep_checkpoints", "format"});
    read_output(o, scene.output);
  }
}

// A [domain] of min and max only (fire, vortons: no periodic axes).
Box closed_domain(const toml::table& root, std::string_view file) {
  const toml::table* dom = table(root, "domain", file);
  if (!dom) throw input_error(file, 1, "missing [domain] table");
  Section d(*dom, "[domain]", file);
  d.check_unknown({"min", "max"});
  return box_of(d);
}

}  // namespace

// [[emitters]] (fire, and the vortex model's passive particles).
std::vector<models::Emitter> parse_emitters(const toml::table& root, std::string_view file, const std::string& base_dir) {
  std::vector<models::Emitter> out;
  for (const toml::table* t : tables(root, "emitters", file)) {
    Section e(*t, "[[emitters]]", file);
    e.check_unknown({"kind", "position", "normal", "radius", "min", "max", "file", "scale", "rate", "lifetime",
                     "temperature", "velocity", "velocity_spread", "stop"});
    models::Emitter em;
    em.label = "emitter at line " + std::to_string(e.line());
    const std::string kind = e.text("kind").value_or("");
    if (kind == "point") {
      em.kind = models::EmitterKind::kPoint;
      em.position = e.required_vec3("position");
    } else if (kind == "disc") {
      em.kind = models::EmitterKind::kDisc;
      em.position = e.required_vec3("position");
      em.normal = e.vec3("normal").value_or(Vec3{0, 0, 1});
      if (dot(em.normal, em.normal) == 0) e.fail(e.node("normal"), "the normal must not be zero");
      em.radius = e.positive("radius");
    } else if (kind == "box") {
      em.kind = models::EmitterKind::kBox;
      em.box = box_of(e);
    } else if (kind == "surface") {
      em.kind = models::EmitterKind::kSurface;
      if (!e.has("file")) e.fail("a surface emitter needs 'file' (STL or OBJ)");
      const geometry::TriangleMesh mesh = mesh_file(e, base_dir);
      const Vec3 at = e.vec3("position").value_or(Vec3{0, 0, 0});
      for (const auto& tri : mesh.triangles) {
        std::array<Vec3, 3> w;
        for (int k = 0; k < 3; ++k)
          for (int a = 0; a < 3; ++a) w[k][a] = at[a] + mesh.vertices[tri[k]][a];
        em.triangles.push_back(w);
      }
    } else {
      e.fail(e.has("kind") ? e.node("kind") : *t, "kind must be \"point\", \"disc\", \"box\" or \"surface\"");
    }
    em.rate = e.required_number("rate");
    if (em.rate < 0) e.fail(e.node("rate"), "rate must be >= 0");
    em.lifetime = e.positive("lifetime");
    em.temperature = e.positive("temperature");
    em.velocity = e.vec3("velocity").value_or(Vec3{0, 0, 0});
    if (const auto v = e.number("velocity_spread")) {
      if (*v < 0) e.fail(e.node("velocity_spread"), "velocity_spread must be >= 0");
      em.velocity_spread = *v;
    }
    if (e.has("stop")) em.stop = e.positive("stop");
    out.push_back(std::move(em));
  }
  return out;
}

// The fire keys of [model] (fire) or [passive] (vortex) into f.
void fire_keys(const Section& m, models::FireSettings& f) {
  if (m.has("ambient_temperature")) f.ambient_temperature = m.positive("ambient_temperature");
  if (const auto v = m.number("cooling")) {
    if (*v < 0) m.fail(m.node("cooling"), "cooling must be >= 0");
    f.cooling = *v;
  }
  if (m.has("drag_time")) f.drag_time = m.positive("drag_time");
  f.wind = m.vec3("wind").value_or(Vec3{0, 0, 0});
  if (const auto v = m.number("turbulence")) {
    if (*v < 0) m.fail(m.node("turbulence"), "turbulence must be >= 0");
    f.turbulence = *v;
  }
  if (m.has("turbulence_scale")) f.turbulence_scale = m.positive("turbulence_scale");
  if (m.has("particle_mass")) f.particle_mass = m.positive("particle_mass");
  if (m.has("cell_size")) f.cell_size = m.positive("cell_size");
  f.seed = m.count("seed").value_or(1);
}

namespace {

// [model] kind = "fire" with its [[emitters]]; [simulation], [domain] as for the other models.
void parse_fire_scene(const toml::table& root, Scene& scene, const std::string& base_dir) {
  const std::string_view file = scene.source;
  {
    Section top(root, "scene", file);
    top.check_unknown({"model", "simulation", "domain", "emitters", "probes", "output", "render"});
  }
  models::FireSettings& f = scene.model.fire;
  Section m(*root.get("model")->as_table(), "[model]", file);
  m.check_unknown({"kind", "ambient_temperature", "cooling", "drag_time", "wind", "turbulence", "turbulence_scale",
                   "particle_mass", "cell_size", "seed"});
  fire_keys(m, f);

  const toml::table* sim = table(root, "simulation", file);
  if (!sim) throw input_error(file, 1, "missing [simulation] table");
  Section s(*sim, "[simulation]", file);
  s.check_unknown({"dt", "steps", "duration", "gravity", "device"});
  f.dt = s.positive("dt");
  scene.device = simulation_device(s);
  scene.steps = simulation_steps(s, f.dt);
  f.gravity = s.vec3("gravity").value_or(Vec3{0, 0, 0});
  f.domain.box = closed_domain(root, file);

  f.emitters = parse_emitters(root, file, base_dir);
  if (f.emitters.empty()) throw input_error(file, 1, "no [[emitters]]: a fire needs at least one");
  scene.probes = parse_probes(root, file);
  parse_output(root, scene);
}

}  // namespace

// The vortex model's keys: [model] of a vortex scene (with `kind`), [vortex] of a sphere scene.
void vortex_keys(const Section& m, models::VortexSettings& v, bool with_kind) {
  if (with_kind)
    m.check_unknown({"kind", "core", "volume", "viscosity", "stretching", "sum", "grid_cells", "ambient_temperature",
                     "cooling", "velocity_cells"});
  else
    m.check_unknown({"core", "volume", "viscosity", "stretching", "sum", "grid_cells", "ambient_temperature", "cooling",
                     "velocity_cells"});
  if (const auto c = m.count("velocity_cells")) {
    if (*c < 2 || *c > 512) m.fail(m.node("velocity_cells"), "velocity_cells must lie in 2 .. 512");
    v.velocity_cells = static_cast<int>(*c);
  }
  v.core = m.positive("core");
  v.volume = m.positive("volume");
  if (const auto x = m.number("viscosity")) {
    if (*x < 0) m.fail(m.node("viscosity"), "viscosity must be >= 0");
    v.viscosity = *x;
  }
  v.stretching = m.flag("stretching").value_or(true);
  const std::string sum = m.text("sum").value_or("grid-far-field");
  if (sum == "grid") v.sum = models::VortexSum::kGrid;
  else if (sum == "grid-far-field") v.sum = models::VortexSum::kGridFarField;
  else if (sum == "direct") v.sum = models::VortexSum::kDirect;
  else m.fail(m.node("sum"), "sum must be \"grid-far-field\", \"grid\" or \"direct\"");
  if (const auto c = m.count("grid_cells")) {
    if (*c < 1 || *c > 4096) m.fail(m.node("grid_cells"), "grid_cells must lie in 1 .. 4096");
    v.grid_cells = static_cast<int>(*c);
  }
  if (m.has("ambient_temperature")) v.ambient_temperature = m.positive("ambient_temperature");
  if (const auto x = m.number("cooling")) {
    if (*x < 0) m.fail(m.node("cooling"), "cooling must be >= 0");
    v.cooling = *x;
  }
}

// [[rings]] (thin vortex rings), [[vortons]] (single ones) and [[lattices]] (blocks of vortons)
// into out, inside v's domain.
void vortex_particles(const toml::table& root, std::string_view file, const models::VortexSettings& v, models::Vortons& out) {
  auto add = [&](const Section& sec, const Vec3& x, const Vec3& alpha, double t) {
    for (int a = 0; a < 3; ++a)
      if (!(x[a] >= v.domain.box.min[a] && x[a] <= v.domain.box.max[a]))
        sec.fail("vorton " + std::to_string(out.size()) + " lies outside the domain");
    out.add(static_cast<std::uint32_t>(out.size()), x, alpha, t);
  };
  for (const toml::table* t : tables(root, "rings", file)) {
    Section r(*t, "[[rings]]", file);
    r.check_unknown({"center", "radius", "circulation", "count", "normal", "temperature"});
    const Vec3 c = r.required_vec3("center");
    const double R = r.positive("radius"), gamma = r.required_number("circulation");
    const auto count = r.count("count").value_or(256);
    if (count < 8 || count > 10'000'000) r.fail(r.node("count"), "count must lie in 8 .. 10^7");
    Vec3 n = r.vec3("normal").value_or(Vec3{0, 0, 1});
    const double len = std::sqrt(dot(n, n));
    if (!(len > 0)) r.fail(r.node("normal"), "the normal must not be zero");
    for (double& q : n) q /= len;
    // Two unit vectors spanning the ring's plane, e1 × e2 = n: the ring moves along n for Γ > 0.
    Vec3 e1 = std::abs(n[0]) < 0.9 ? Vec3{0, -n[2], n[1]} : Vec3{-n[2], 0, n[0]};
    const double l1 = std::sqrt(dot(e1, e1));
    for (double& q : e1) q /= l1;
    const Vec3 e2{n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]};
    const double ds = 2 * std::numbers::pi * R / double(count);
    const double temp = r.number("temperature").value_or(v.ambient_temperature);
    for (std::uint64_t k = 0; k < count; ++k) {
      const double th = 2 * std::numbers::pi * (double(k) + 0.5) / double(count), co = std::cos(th), si = std::sin(th);
      Vec3 x, a;
      for (int q = 0; q < 3; ++q) x[q] = c[q] + R * (co * e1[q] + si * e2[q]), a[q] = gamma * ds * (-si * e1[q] + co * e2[q]);
      add(r, x, a, temp);
    }
  }
  for (const toml::table* t : tables(root, "vortons", file)) {
    Section q(*t, "[[vortons]]", file);
    q.check_unknown({"position", "strength", "temperature"});
    add(q, q.required_vec3("position"), q.vec3("strength").value_or(Vec3{0, 0, 0}),
        q.number("temperature").value_or(v.ambient_temperature));
  }
  for (const toml::table* t : tables(root, "lattices", file)) {
    Section q(*t, "[[lattices]]", file);
    q.check_unknown({"min", "max", "spacing", "strength", "temperature"});
    const Vec3 lo = q.required_vec3("min"), hi = q.required_vec3("max");
    const double h = q.positive("spacing");
    double cells[3];  // in double until checked, as for the blocks
    for (int a = 0; a < 3; ++a) cells[a] = std::floor((hi[a] - lo[a]) / h + 1e-9);
    if (!(cells[0] >= 1 && cells[1] >= 1 && cells[2] >= 1)) q.fail("the lattice is thinner than one spacing");
    if (!(cells[0] * cells[1] * cells[2] <= 1e8)) q.fail("more than 10^8 vortons");
    const long count[3] = {static_cast<long>(cells[0]), static_cast<long>(cells[1]), static_cast<long>(cells[2])};
    const Vec3 a = q.vec3("strength").value_or(Vec3{0, 0, 0});
    const double temp = q.number("temperature").value_or(v.ambient_temperature);
    for (long k = 0; k < count[2]; ++k)
      for (long j = 0; j < count[1]; ++j)
        for (long i = 0; i < count[0]; ++i)
          add(q, {lo[0] + (double(i) + 0.5) * h, lo[1] + (double(j) + 0.5) * h, lo[2] + (double(k) + 0.5) * h}, a, temp);
  }
  if (out.size() == 0) throw input_error(file, 1, "no vortons: add [[rings]], [[vortons]] or [[lattices]]");
}

// [passive] and [[emitters]]: the vortex model's passive fire particles.
void vortex_passive(const toml::table& root, std::string_view file, const std::string& base_dir, models::VortexSettings& v) {
  // Passive fire particles: [[emitters]] with the fire keys in [passive]; they follow the air
  // closely unless drag_time says otherwise.
  v.passive.drag_time = 0.01;
  if (const toml::table* pt = table(root, "passive", file)) {
    Section ps(*pt, "[passive]", file);
    ps.check_unknown({"ambient_temperature", "cooling", "drag_time", "wind", "turbulence", "turbulence_scale",
                      "particle_mass", "cell_size", "seed"});
    fire_keys(ps, v.passive);
  }
  v.passive.emitters = parse_emitters(root, file, base_dir);
  if (root.contains("passive") && v.passive.emitters.empty())
    throw input_error(file, line_of(*root.get("passive")), "[passive] needs [[emitters]]");
}

namespace {

// [model] kind = "vortex": [[rings]] (thin vortex rings), [[vortons]] (single ones) and
// [[lattices]] (blocks of vortons, e.g. a hot blob with no vorticity yet).
void parse_vortex_scene(const toml::table& root, Scene& scene, const std::string& base_dir) {
  const std::string_view file = scene.source;
  {
    Section top(root, "scene", file);
    top.check_unknown({"model", "simulation", "domain", "rings", "vortons", "lattices", "probes", "output", "render",
                       "emitters", "passive"});
  }
  models::VortexSettings& v = scene.model.vortex;
  vortex_keys(Section(*root.get("model")->as_table(), "[model]", file), v, true);
  const toml::table* sim = table(root, "simulation", file);
  if (!sim) throw input_error(file, 1, "missing [simulation] table");
  Section s(*sim, "[simulation]", file);
  s.check_unknown({"dt", "steps", "duration", "gravity", "force_dt", "device"});
  v.dt = s.positive("dt");
  scene.device = simulation_device(s);
  scene.steps = simulation_steps(s, v.dt);
  v.gravity = s.vec3("gravity").value_or(Vec3{0, 0, 0});
  v.allow_large_dt = s.flag("force_dt").value_or(false);
  v.domain.box = closed_domain(root, file);
  vortex_particles(root, file, v, scene.model.vortons);
  vortex_passive(root, file, base_dir, v);
  scene.probes = parse_probes(root, file);
  parse_output(root, scene);
}

}  // namespace

void parse_model_scene(const toml::table& root, Scene& scene, const std::string& base_dir) {
  scene.render = parse_render(root, scene.source);
  if (scene.model.kind == ModelKind::kFire) {
    parse_fire_scene(root, scene, base_dir);
    return;
  }
  if (scene.model.kind == ModelKind::kVortex) {
    parse_vortex_scene(root, scene, base_dir);
    return;
  }
  const std::string_view file = scene.source;
  const bool sph = scene.model.kind == ModelKind::kSph;
  {
    Section top(root, "scene", file);
    top.check_unknown({"model", "simulation", "domain", "fluid", "soft_bodies", "walls", "probes", "output", "render"});
    if (sph && root.contains("soft_bodies"))
      throw input_error(file, line_of(*root.get("soft_bodies")), "[[soft_bodies]] need [model] kind = \"spring-mass\"");
  }
  // [model]
  Section m(*root.get("model")->as_table(), "[model]", file);
  models::SphSettings& ss = scene.model.sph;
  models::SpringMassSettings& sm = scene.model.spring_mass;
  if (sph) {
    sph_keys(m, ss, true);
  } else {
    spring_mass_keys(m, sm, true);
  }

  // [simulation]
  const toml::table* sim = table(root, "simulation", file);
  if (!sim) throw input_error(file, 1, "missing [simulation] table");
  Section s(*sim, "[simulation]", file);
  s.check_unknown({"dt", "steps", "duration", "gravity", "force_dt", "max_speed", "device"});
  const double dt = s.positive("dt");
  scene.device = simulation_device(s);
  scene.steps = simulation_steps(s, dt);
  const Vec3 gravity = s.vec3("gravity").value_or(Vec3{0, 0, 0});
  const bool force_dt = s.flag("force_dt").value_or(false);
  models::ModelDomain domain;
  if (s.has("max_speed")) domain.max_speed = s.positive("max_speed");

  // [domain]
  const toml::table* dom = table(root, "domain", file);
  if (!dom) throw input_error(file, 1, "missing [domain] table");
  Section d(*dom, "[domain]", file);
  d.check_unknown({"min", "max", "periodic"});
  domain.box = {d.required_vec3("min"), d.required_vec3("max")};
  for (int a = 0; a < 3; ++a)
    if (!(domain.box.max[a] > domain.box.min[a])) d.fail(d.node("max"), "max must be greater than min on every axis");
  if (d.has("periodic")) {
    const toml::array* a = d.node("periodic").as_array();
    if (!a || a->size() != 3 || !std::all_of(a->begin(), a->end(), [](const toml::node& e) { return e.is_boolean(); }))
      d.fail(d.node("periodic"), "key 'periodic' must be an array of 3 booleans");
    for (std::size_t i = 0; i < 3; ++i) domain.periodic[i] = (*a)[i].value<bool>().value();
  }

  // [[walls]]: planes and boxes (containers), no material: the model's own law applies.
  std::vector<Wall> walls;
  for (const toml::table* t : tables(root, "walls", file)) {
    Section w(*t, "[[walls]]", file);
    w.check_unknown({"type", "point", "normal", "min", "max"});
    const std::string type = w.text("type").value_or("");
    if (type == "plane" || type == "box") {
      for (const Wall& p : wall_planes(w, type)) walls.push_back(p);
    } else {
      w.fail(w.has("type") ? w.node("type") : *t, "key 'type' must be \"plane\" or \"box\" (mesh walls are for DEM)");
    }
  }

  // [[fluid]] and [[soft_bodies]]: lattice blocks.
  const double dx = sph ? ss.spacing : 2.0 * sm.radius;
  models::ParticleSet& p = scene.model.particles;
  LatticeBlocks lattice{file, dx, domain.box, walls, p, &scene.model.bonds, {}, {}};
  auto fill = [&](const Block& b, bool bonded) { lattice.fill(b, bonded); };
  for (const toml::table* t : tables(root, "fluid", file)) {
    Section f(*t, "[[fluid]]", file);
    f.check_unknown({"min", "max", "velocity"});
    fill(parse_block(f, false), false);
  }
  for (const toml::table* t : tables(root, "soft_bodies", file)) {
    Section f(*t, "[[soft_bodies]]", file);
    f.check_unknown({"min", "max", "velocity", "angular_velocity"});
    fill(parse_block(f, true), true);
  }
  if (p.size() == 0) throw input_error(file, 1, sph ? "no particles: add [[fluid]] blocks" : "no particles: add [[fluid]] or [[soft_bodies]] blocks");

  scene.probes = parse_probes(root, file);

  parse_output(root, scene);

  if (sph) {
    ss.dt = dt, ss.gravity = gravity, ss.domain = domain, ss.walls = walls, ss.allow_large_dt = force_dt;
  } else {
    sm.dt = dt, sm.gravity = gravity, sm.domain = domain, sm.walls = walls, sm.allow_large_dt = force_dt;
  }
}

}  // namespace cascade::scene_detail
