// What changes during a run: [[insert]] and [[remove]] (spheres entering a region at a rate,
// leaving through an outlet) and [[events]] (staged runs).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/generators.hpp"
#include "cascade/dem/particle_flow.hpp"
#include "scene_section.hpp"

namespace cascade::scene_detail {

namespace {

// A box (region_min, region_max) or a cylinder = { base, axis, radius, length }.
FlowRegion parse_region(const Section& s, const toml::table& t, std::string_view file) {
  FlowRegion region;
  if (s.has("cylinder")) {
    if (s.has("region_min") || s.has("region_max"))
      s.fail(s.node("cylinder"), "give either 'region_min' and 'region_max' (a box) or 'cylinder', not both");
    const toml::table* c = s.node("cylinder").as_table();
    if (!c) s.fail(s.node("cylinder"), "'cylinder' must be a table: cylinder = { base = [x, y, z], axis = [0, 0, 1], radius = R, length = L }");
    Section cyl(*c, s.name() + " cylinder", file);
    cyl.check_unknown({"base", "axis", "radius", "length"});
    Cylinder k;
    k.base = cyl.required_vec3("base");
    k.axis = cyl.vec3("axis").value_or(Vec3{0, 0, 1});
    const double len = std::sqrt(dot(k.axis, k.axis));
    if (!(len > 0) || !std::isfinite(len)) cyl.fail(cyl.node("axis"), "the axis must be a non-zero vector");
    k.axis = {k.axis[0] / len, k.axis[1] / len, k.axis[2] / len};
    k.radius = cyl.positive("radius");
    k.length = cyl.positive("length");
    region.cylinder = k;
    return region;
  }
  (void)t;
  region.box = {s.required_vec3("region_min"), s.required_vec3("region_max")};
  for (int a = 0; a < 3; ++a)
    if (!(region.box.max[a] > region.box.min[a]))
      s.fail(s.node("region_max"), "region_max must be greater than region_min on every axis");
  return region;
}

// A face of a mesh (file, scale, position) swept `length` (default: the largest diameter, 1.5
// times) along `direction` (default: the velocity's): particles appear in front of it.
SweptFace parse_face(const Section& s, const std::string& base_dir, double r_max) {
  if (s.has("region_min") || s.has("region_max") || s.has("cylinder"))
    s.fail(s.node("file"), "give one region: 'file' (a mesh face), 'region_min' and 'region_max', or 'cylinder'");
  const geometry::TriangleMesh mesh = mesh_file(s, base_dir);
  const Vec3 at = s.vec3("position").value_or(Vec3{0, 0, 0});
  SweptFace f;
  for (const auto& tri : mesh.triangles) {
    std::array<Vec3, 3> t;
    for (int k = 0; k < 3; ++k) t[k] = add(mesh.vertices[tri[k]], at);
    f.triangles.push_back(t);
  }
  if (!(f.area() > 0)) s.fail(s.node("file"), "the face has no area");
  Vec3 d = s.vec3("direction").value_or(s.vec3("velocity").value_or(Vec3{0, 0, 0}));
  const double len = std::sqrt(dot(d, d));
  if (!(len > 0) || !std::isfinite(len))
    s.fail(s.has("direction") ? s.node("direction") : s.node("file"),
           "a face needs the direction particles enter along: 'direction', or a non-zero 'velocity'");
  f.direction = {d[0] / len, d[1] / len, d[2] / len};
  f.length = s.has("length") ? s.positive("length") : 3.0 * r_max;
  if (f.length < 2.0 * r_max) s.fail(s.node("length"), "length must hold the largest sphere (at least 2 radius_max)");
  return f;
}

// radius, radius_min + radius_max (+ distribution), or psd = [[d, cumulative mass fraction], ...].
RadiusDef parse_sizes(const Section& s) {
  RadiusDef r;
  const int given = int(s.has("radius")) + int(s.has("radius_min") || s.has("radius_max")) + int(s.has("psd"));
  if (given != 1) s.fail("give the sizes as one of: 'radius', 'radius_min' and 'radius_max', or a sieve curve 'psd'");
  if (s.has("psd")) {
    const toml::array* a = s.node("psd").as_array();
    if (!a) s.fail(s.node("psd"), "'psd' must be a list of [diameter, cumulative mass fraction] pairs");
    for (const toml::node& e : *a) {
      const toml::array* pair = e.as_array();
      if (!pair || pair->size() != 2 || !(*pair)[0].is_number() || !(*pair)[1].is_number())
        s.fail(e, "each point of 'psd' is [diameter [m], cumulative mass fraction]");
      r.psd.push_back({(*pair)[0].value<double>().value(), (*pair)[1].value<double>().value()});
    }
    try {
      validate_psd(r.psd);
    } catch (const GenerateError& e) {
      s.fail(s.node("psd"), e.what());
    }
    r.min = 0.5 * r.psd.front()[0], r.max = 0.5 * r.psd.back()[0];
    return r;
  }
  if (s.has("radius")) {
    r.min = r.max = s.positive("radius");
  } else {
    r.min = s.positive("radius_min");
    r.max = s.positive("radius_max");
    if (r.max < r.min) s.fail(s.node("radius_max"), "radius_max must be >= radius_min");
  }
  const std::string distribution = s.text("distribution").value_or("uniform");
  if (distribution != "uniform" && distribution != "lognormal")
    s.fail(s.node("distribution"), "distribution must be \"uniform\" or \"lognormal\"");
  r.lognormal = distribution == "lognormal";
  return r;
}

std::string flow_name(const Section& s, const std::string& fallback) {
  const std::string name = s.text("name").value_or(fallback);
  if (name.empty() || name.find_first_of(" ,\"\t\n") != std::string::npos)
    s.fail(s.node("name"), "a name is a column prefix in stats.csv: non-empty, without spaces, commas or quotes");
  return name;
}

std::uint64_t steps_between(const Section& s, double dt, double fallback_seconds) {
  if (s.has("every")) {
    const auto n = s.count_in("every", 1, std::uint64_t{1} << 40);
    return *n;
  }
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(fallback_seconds / dt)));
}

}  // namespace

void parse_flow(const toml::table& root, std::string_view file, const std::string& base_dir, Scene& scene) {
  DemSettings& st = scene.settings;
  const double dt = st.dt;
  struct Refill {
    std::size_t insert;
    std::string outlet;
    std::size_t line;
  };
  std::vector<Refill> refills;  // resolved once the outlets are read
  for (const toml::table* t : tables(root, "insert", file)) {
    Section s(*t, "[[insert]]", file);
    s.check_unknown({"name", "material", "radius", "radius_min", "radius_max", "distribution", "psd", "region_min",
                     "region_max", "cylinder", "file", "scale", "position", "direction", "length", "rate", "mass_rate",
                     "refill", "start", "stop", "count", "every", "velocity", "velocity_spread", "seed"});
    InsertDef d;
    d.name = flow_name(s, "insert" + std::to_string(scene.inserts.size()));
    d.material = material_index(s, st.materials, true);
    d.radius = parse_sizes(s);
    if (s.has("file")) {
      d.region.face = parse_face(s, base_dir, d.radius.max);
    } else {
      for (const char* k : {"scale", "position", "direction", "length"})
        if (s.has(k)) s.fail(s.node(k), "'" + std::string(k) + "' goes with a face: file = \"inlet.stl\"");
      d.region = parse_region(s, *t, file);
    }
    if (int(s.has("rate")) + int(s.has("mass_rate")) + int(s.has("refill")) != 1)
      s.fail("give one of 'rate' [particles/s], 'mass_rate' [kg/s] or 'refill' (an outlet's name)");
    if (s.has("rate")) d.rate = s.positive("rate");
    if (s.has("mass_rate")) d.mass_rate = s.positive("mass_rate");
    if (s.has("refill")) refills.push_back({scene.inserts.size(), *s.text("refill"), s.line()});
    d.start = s.number("start").value_or(0.0);
    if (!(d.start >= 0) || !std::isfinite(d.start)) s.fail(s.node("start"), "start must be a time >= 0 [s]");
    if (s.has("stop")) {
      d.stop = s.required_number("stop");
      if (!(d.stop > d.start) || !std::isfinite(d.stop)) s.fail(s.node("stop"), "stop must be a time after start [s]");
    }
    d.total = s.count("count").value_or(0);
    d.every = steps_between(s, dt, 0.01);
    d.velocity = s.vec3("velocity").value_or(Vec3{0, 0, 0});
    d.velocity_spread = s.number("velocity_spread").value_or(0.0);
    if (!(d.velocity_spread >= 0) || !std::isfinite(d.velocity_spread))
      s.fail(s.node("velocity_spread"), "velocity_spread must be a speed >= 0 [m/s]");
    d.seed = s.count("seed").value_or(scene.seed) * 0x9E3779B97F4A7C15ull + scene.inserts.size();
    // The smallest sphere it brings sets the time step the scene needs.
    const Material& m = st.materials[static_cast<std::size_t>(d.material)];
    if (st.law == ContactLaw::kHertzMindlin && !st.allow_large_dt && dt > 0.3 * rayleigh_time_step(d.radius.min, m))
      s.fail("its smallest spheres (radius " + std::to_string(d.radius.min) + " m) need dt <= " +
             std::to_string(0.3 * rayleigh_time_step(d.radius.min, m)) +
             " s (0.3 of their Rayleigh step), or force_dt = true in [simulation]");
    scene.inserts.push_back(d);
  }
  for (const toml::table* t : tables(root, "remove", file)) {
    Section s(*t, "[[remove]]", file);
    s.check_unknown({"name", "region_min", "region_max", "cylinder", "every"});
    RemoveDef d;
    d.name = flow_name(s, "outlet" + std::to_string(scene.removes.size()));
    d.region = parse_region(s, *t, file);
    d.every = steps_between(s, dt, 0.001);
    scene.removes.push_back(d);
  }
  for (const Refill& r : refills) {
    int found = -1;
    for (std::size_t o = 0; o < scene.removes.size(); ++o)
      if (scene.removes[o].name == r.outlet) found = static_cast<int>(o);
    if (found < 0)
      throw input_error(file, r.line, "[[insert]]: refill = \"" + r.outlet + "\" names no [[remove]] outlet");
    scene.inserts[r.insert].refill = found;
  }
  if (scene.inserts.empty()) return;
  // The neighbour-list skin defaults to 0.3 of the smallest radius: of the spheres to come too.
  if (!(st.skin > 0)) {
    double smallest = std::numeric_limits<double>::infinity();
    for (double r : scene.particles.radius) smallest = std::min(smallest, r);
    for (const InsertDef& d : scene.inserts) smallest = std::min(smallest, d.radius.min);
    st.skin = 0.3 * smallest;
  }
}

void parse_events(const toml::table& root, std::string_view file, Scene& scene) {
  const double dt = scene.settings.dt;
  // Walls that start out (active = false) are taken out before the first step.
  for (std::size_t w = 0; w < scene.walls.size(); ++w)
    if (!scene.walls[w].active) {
      EventDef e;
      e.action = EventDef::Action::kRemoveWall;
      e.wall = w;
      scene.events.push_back(e);
    }
  for (const toml::table* t : tables(root, "events", file)) {
    Section s(*t, "[[events]]", file);
    s.check_unknown({"time", "step", "action", "wall", "gravity", "material", "friction", "rolling_friction",
                     "restitution", "cohesion_energy_density", "work_of_adhesion", "velocity", "angular_velocity"});
    EventDef e;
    e.line = s.line();
    if (s.has("time") == s.has("step")) s.fail("give the event's 'time' [s] or its 'step', one of the two");
    if (s.has("time")) {
      const double time = s.required_number("time");
      if (!(time >= 0) || !std::isfinite(time) || time / dt > 1e15) s.fail(s.node("time"), "time must be a number >= 0 [s]");
      e.step = static_cast<std::uint64_t>(std::llround(time / dt));
    } else {
      e.step = *s.count("step");
    }
    const std::string action = s.text("action").value_or("");
    auto wall = [&]() {
      const auto name = s.text("wall");
      if (!name) s.fail("this action needs 'wall' (the name of a [[walls]] table)");
      for (std::size_t w = 0; w < scene.walls.size(); ++w)
        if (scene.walls[w].name == *name) return w;
      std::string names;
      for (const WallRef& r : scene.walls) names += (names.empty() ? "" : ", ") + r.name;
      s.fail(s.node("wall"), "no wall named '" + *name + "' (the walls: " + (names.empty() ? "none" : names) + ")");
    };
    auto only = [&](std::initializer_list<const char*> keys) {
      for (const char* k : {"wall", "gravity", "material", "friction", "rolling_friction", "restitution",
                            "cohesion_energy_density", "work_of_adhesion", "velocity", "angular_velocity"})
        if (s.has(k) && std::find_if(keys.begin(), keys.end(), [&](const char* a) { return std::string(a) == k; }) == keys.end())
          s.fail(s.node(k), "'" + std::string(k) + "' does not go with action = \"" + action + "\"");
    };
    if (action == "remove_wall" || action == "add_wall") {
      only({"wall"});
      e.action = action == "remove_wall" ? EventDef::Action::kRemoveWall : EventDef::Action::kAddWall;
      e.wall = wall();
    } else if (action == "gravity") {
      only({"gravity"});
      e.action = EventDef::Action::kGravity;
      e.gravity = s.required_vec3("gravity");
    } else if (action == "material") {
      only({"material", "friction", "rolling_friction", "restitution", "cohesion_energy_density", "work_of_adhesion"});
      e.action = EventDef::Action::kMaterial;
      e.material = material_index(s, scene.settings.materials, true);
      e.values = scene.settings.materials[static_cast<std::size_t>(e.material)];
      // Earlier events on this material come first: their values carry on.
      for (const EventDef& before : scene.events)
        if (before.action == EventDef::Action::kMaterial && before.material == e.material && before.step <= e.step)
          e.values = before.values;
      if (s.has("friction")) e.values.friction = s.required_number("friction");
      if (s.has("rolling_friction")) e.values.rolling_friction = s.required_number("rolling_friction");
      if (s.has("restitution")) e.values.restitution = s.required_number("restitution");
      if (s.has("cohesion_energy_density")) e.values.cohesion_energy_density = s.required_number("cohesion_energy_density");
      if (s.has("work_of_adhesion")) e.values.work_of_adhesion = s.required_number("work_of_adhesion");
      if (!(e.values.friction >= 0) || !(e.values.rolling_friction >= 0) || !(e.values.cohesion_energy_density >= 0) ||
          !(e.values.work_of_adhesion >= 0) || !(e.values.restitution > 0 && e.values.restitution <= 1))
        s.fail("friction, rolling_friction, cohesion_energy_density and work_of_adhesion must be >= 0, restitution in (0, 1]");
      if (e.values.work_of_adhesion > 0 && scene.settings.law != ContactLaw::kHertzMindlin)
        s.fail(s.node("work_of_adhesion"), "work_of_adhesion (JKR adhesion) needs contact_law = \"hertz-mindlin\"");
    } else if (action == "motion") {
      // A mesh wall's velocity and angular velocity from then on: a step into its schedule.
      only({"wall", "velocity", "angular_velocity"});
      const WallRef& ref = scene.walls[wall()];
      if (!ref.body_id) s.fail(s.node("wall"), "only a mesh wall moves ('" + ref.name + "' is a plane or a box)");
      if (!s.has("velocity") && !s.has("angular_velocity")) s.fail("give 'velocity' and/or 'angular_velocity'");
      auto& motions = scene.mesh.settings.wall_motions;
      auto it = std::find_if(motions.begin(), motions.end(), [&](const WallMotionOf& m) { return m.body_id == *ref.body_id; });
      if (it == motions.end()) {
        const RigidBodies& b = scene.mesh.bodies;
        std::size_t i = 0;
        while (b.id[i] != *ref.body_id) ++i;
        WallMotion m;
        m.velocity = {b.vx[i], b.vy[i], b.vz[i]};
        m.axis_point = {b.x[i], b.y[i], b.z[i]};
        motions.push_back({*ref.body_id, m});
        it = motions.end() - 1;
      }
      WallMotion& m = it->motion;
      const double at = double(e.step) * dt;
      const Twist before = m.at(at);
      if (!m.scheduled()) m.schedule = {{0.0, m.velocity, m.angular_velocity}};
      std::erase_if(m.schedule, [&](const MotionKey& k) { return k.time >= at; });
      m.schedule.push_back({at, before.velocity, before.angular_velocity});
      m.schedule.push_back({at + dt, s.vec3("velocity").value_or(before.velocity),
                            s.vec3("angular_velocity").value_or(before.angular_velocity)});
      continue;  // in the schedule: nothing left to do during the run
    } else if (action == "checkpoint") {
      only({});
      e.action = EventDef::Action::kCheckpoint;
    } else {
      s.fail(s.has("action") ? s.node("action") : *t,
             "action must be \"remove_wall\", \"add_wall\", \"motion\", \"gravity\", \"material\" or \"checkpoint\"");
    }
    scene.events.push_back(e);
  }
  std::stable_sort(scene.events.begin(), scene.events.end(),
                   [](const EventDef& a, const EventDef& b) { return a.step < b.step; });
}

}  // namespace cascade::scene_detail
