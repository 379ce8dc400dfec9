// [[walls]]: planes, boxes and mesh walls (with their motion), each by name.
#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "scene_section.hpp"

namespace cascade::scene_detail {

namespace {

// A mesh wall's motion: velocity, angular_velocity about axis_point (default: where the file's
// origin is placed), surface_velocity, or a schedule `motion = [{ time, velocity,
// angular_velocity }, ...]` of velocities that change linearly between its keys.
WallMotion parse_wall_motion(const Section& w, const toml::table& t, std::string_view file, const Vec3& position) {
  WallMotion m;
  m.axis_point = w.vec3("axis_point").value_or(position);
  m.surface_velocity = w.vec3("surface_velocity").value_or(Vec3{0, 0, 0});
  if (w.has("motion")) {
    for (const char* key : {"velocity", "angular_velocity"})
      if (w.has(key)) w.fail(w.node(key), std::string("give either '") + key + "' or a 'motion' schedule, not both");
    if (!w.node("motion").is_array() || !w.node("motion").as_array()->is_array_of_tables() ||
        w.node("motion").as_array()->empty())
      w.fail(w.node("motion"), "'motion' must be a list of keys: motion = [{ time = 0, velocity = [0, 0, 0], angular_velocity = [0, 0, 0] }, ...]");
    for (const toml::table* k : tables(t, "motion", file)) {
      Section key(*k, "[[walls]] motion key", file);
      key.check_unknown({"time", "velocity", "angular_velocity"});
      MotionKey mk;
      mk.time = key.required_number("time");
      mk.velocity = key.vec3("velocity").value_or(Vec3{0, 0, 0});
      mk.angular_velocity = key.vec3("angular_velocity").value_or(Vec3{0, 0, 0});
      if (!m.schedule.empty() && !(mk.time > m.schedule.back().time))
        key.fail(key.node("time"), "the keys' times must increase (this one is not after the key before it)");
      m.schedule.push_back(mk);
    }
  } else {
    m.velocity = w.vec3("velocity").value_or(Vec3{0, 0, 0});
    m.angular_velocity = w.vec3("angular_velocity").value_or(Vec3{0, 0, 0});
  }
  try {
    validate(m, "[[walls]]");
  } catch (const Error& e) {
    w.fail(e.what());
  }
  return m;
}

// Whether a motion needs more than a constant velocity (which RigidBodies holds by itself).
}  // namespace

bool beyond_constant_velocity(const WallMotion& m) {
  const Vec3& s = m.surface_velocity;
  return m.scheduled() || m.turns() || s[0] != 0 || s[1] != 0 || s[2] != 0;
}


// [[walls]]: planes and boxes into the settings; mesh walls returned (they become fixed bodies).
std::vector<MeshWall> parse_walls(const toml::table& root, std::string_view file, const std::string& base_dir,
                                  DemSettings& st, std::vector<WallRef>& refs) {
  std::vector<MeshWall> mesh_walls;
  std::size_t wall_index = 0;
  for (const toml::table* t : tables(root, "walls", file)) {
    Section w(*t, "[[walls]]", file);
    const std::string kind = w.text("type").value_or("");
    if (kind == "plane" || kind == "box")
      for (const char* key : {"velocity", "angular_velocity", "axis_point", "surface_velocity", "motion"})
        if (w.has(key))
          w.fail(w.node(key), "a " + kind + " wall cannot move (moving walls are mesh walls: type = \"mesh\" with '" + key + "')");
    if (kind == "plane") w.check_unknown({"type", "point", "normal", "material", "name", "active"});
    else if (kind == "box") w.check_unknown({"type", "min", "max", "material", "name", "active"});
    else w.check_unknown({"type", "material", "file", "scale", "margin", "position", "velocity", "angular_velocity",
                          "axis_point", "surface_velocity", "motion", "name", "active"});
    const std::string wall_name = w.text("name").value_or("wall" + std::to_string(wall_index));
    ++wall_index;
    for (const WallRef& earlier : refs)
      if (earlier.name == wall_name) w.fail(w.has("name") ? w.node("name") : *t, "a second wall named '" + wall_name + "'");
    const bool active = w.flag("active").value_or(true);
    if (w.has("name") && (wall_name.empty() || wall_name.find_first_of(" ,\"\t\n") != std::string::npos))
      w.fail(w.node("name"), "a wall's name is a column prefix in stats.csv: non-empty, without spaces, commas or quotes");
    if (kind == "mesh") {
      const int wall_material = material_index(w, st.materials, false);
      if (!w.has("file")) w.fail("a mesh wall needs 'file'");
      const geometry::TriangleMesh mesh = mesh_file(w, base_dir);
      const double margin = w.number("margin").value_or(0.0);
      if (margin < 0) w.fail(w.node("margin"), "margin must be >= 0");
      const Vec3 position = w.vec3("position").value_or(Vec3{0, 0, 0});
      mesh_walls.push_back({MeshShape::boundary("wall at line " + std::to_string(w.line()), mesh, margin), wall_material,
                            position, parse_wall_motion(w, *t, file, position), wall_name, w.line()});
      refs.push_back({wall_name, {}, std::nullopt, active, w.has("name")});  // its body id when the groups are assembled
      continue;
    }
    const std::string type = w.text("type").value_or("");
    const int mat = material_index(w, st.materials, false);
    if (type == "plane" || type == "box") {
      WallRef ref{wall_name, {}, std::nullopt, active, w.has("name")};
      for (const Wall& q : wall_planes(w, type)) {
        ref.planes.push_back(st.walls.size());
        st.walls.push_back(Wall{q.point, q.normal, mat, q.label});
      }
      refs.push_back(std::move(ref));
    } else {
      w.fail(w.has("type") ? w.node("type") : *t, "key 'type' must be \"plane\", \"box\" or \"mesh\"");
    }
  }

  return mesh_walls;
}

}  // namespace cascade::scene_detail
