#include "mesh_engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "mesh_detail.hpp"

namespace cascade {

using mesh_detail::body_name;


// ---- shapes and bodies ------------------------------------------------------------------

namespace {
/// The unit quaternion of a proper rotation matrix (Shepperd's method: the largest of the
/// four candidate divisors, for accuracy).
Quat quaternion_of(const geometry::Mat3& m) {
  const double tr = m[0][0] + m[1][1] + m[2][2];
  Quat q;
  if (tr >= m[0][0] && tr >= m[1][1] && tr >= m[2][2]) {
    const double s = 2 * std::sqrt(1 + tr);
    q = {0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s};
  } else if (m[0][0] >= m[1][1] && m[0][0] >= m[2][2]) {
    const double s = 2 * std::sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
    q = {(m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s};
  } else if (m[1][1] >= m[2][2]) {
    const double s = 2 * std::sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
    q = {(m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s};
  } else {
    const double s = 2 * std::sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
    q = {(m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s};
  }
  return q;
}

void triangle_spheres(MeshShape& s) {
  s.triangle_centre.clear();
  s.triangle_radius.clear();
  for (const auto& t : s.mesh.triangles) {
    const Vec3 &a = s.mesh.vertices[t[0]], &b = s.mesh.vertices[t[1]], &c = s.mesh.vertices[t[2]];
    const Vec3 m = mul(add(add(a, b), c), 1.0 / 3.0);
    const double r = std::sqrt(std::max({dot(sub(a, m), sub(a, m)), dot(sub(b, m), sub(b, m)), dot(sub(c, m), sub(c, m))}));
    s.triangle_centre.push_back(m);
    s.triangle_radius.push_back(r);
  }
}
}  // namespace

MeshShape MeshShape::particle(std::string name, const geometry::TriangleMesh& mesh, double margin) {
  if (!(margin >= 0) || !std::isfinite(margin)) throw Error("shape " + name + ": margin must be a number >= 0");
  geometry::validate_closed_mesh(mesh, "shape " + name);
  const geometry::MassProperties mp = geometry::mass_properties(mesh);
  MeshShape s;
  s.name = std::move(name);
  s.mesh = geometry::to_body_frame(mesh, mp);
  s.volume = mp.volume;
  s.moments = mp.principal_moments;
  s.body_to_mesh = quaternion_of(mp.principal_axes);
  s.radius = geometry::bounding_radius(s.mesh);
  s.margin = margin;
  triangle_spheres(s);
  return s;
}

MeshShape MeshShape::boundary(std::string name, const geometry::TriangleMesh& mesh, double margin) {
  if (!(margin >= 0) || !std::isfinite(margin)) throw Error("shape " + name + ": margin must be a number >= 0");
  geometry::validate_mesh(mesh, "shape " + name);
  MeshShape s;
  s.name = std::move(name);
  s.mesh = mesh;
  s.wall = true;
  s.margin = margin;
  s.radius = geometry::bounding_radius(s.mesh);
  triangle_spheres(s);
  return s;
}

void RigidBodies::add(std::uint32_t body_id, const MeshShape& s, int shape_index, const Material* m,
                      int material_index, Vec3 position, std::array<double, 4> q, Vec3 velocity, Vec3 spin) {
  const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(qn > 0)) throw Error("body " + std::to_string(body_id) + ": orientation must be a non-zero quaternion");
  for (double& c : q) c /= qn;
  q = multiply(q, s.body_to_mesh);  // body frame → mesh frame → world
  const double density = m ? m->density : 0.0;
  const bool fixed = s.wall;
  const double body_mass = fixed ? 0.0 : density * s.volume;
  x.push_back(position[0]), y.push_back(position[1]), z.push_back(position[2]);
  vx.push_back(velocity[0]), vy.push_back(velocity[1]), vz.push_back(velocity[2]);
  qw.push_back(q[0]), qx.push_back(q[1]), qy.push_back(q[2]), qz.push_back(q[3]);
  const Vec3 moments = fixed ? Vec3{} : mul(s.moments, density);
  i1.push_back(moments[0]), i2.push_back(moments[1]), i3.push_back(moments[2]);
  // L = R I Rᵀ ω.
  const Vec3 w_body = rotate_back(q, spin);
  const Vec3 l = rotate(q, {moments[0] * w_body[0], moments[1] * w_body[1], moments[2] * w_body[2]});
  lx.push_back(l[0]), ly.push_back(l[1]), lz.push_back(l[2]);
  for (auto* f : {&fx, &fy, &fz, &tx, &ty, &tz}) f->push_back(0.0);
  mass.push_back(body_mass);
  inv_mass.push_back(fixed || !(body_mass > 0) ? 0.0 : 1.0 / body_mass);
  id.push_back(body_id);
  shape.push_back(shape_index);
  material.push_back(material_index);
}

// ---- the system -------------------------------------------------------------------------

MeshEngine::MeshEngine(MeshSettings settings, std::vector<MeshShape> shapes, RigidBodies bodies)
    : s_(std::move(settings)), shapes_(std::move(shapes)), b_(std::move(bodies)) {
  if (!(s_.dt > 0) || !std::isfinite(s_.dt)) throw Error("dt must be a positive number");
  for (Wall& wall : s_.walls) {
    const double len = std::sqrt(dot(wall.normal, wall.normal));
    if (!(len > 0.0) || !std::isfinite(len)) throw Error(wall.label + ": the normal must be a non-zero vector");
    for (double& v : wall.normal) v /= len;
    if (wall.material >= static_cast<int>(s_.materials.size())) throw Error(wall.label + ": unknown material");
  }
  check_bodies();
  set_up_motions();
  active_.assign(b_.size(), 1);
  plane_active_.assign(s_.walls.size(), 1);
  note_layout_change();
  compute_coefficients();
  // Critical time step sqrt(m*/k) over the pairs that can occur: the lightest pair of moving
  // bodies and the lightest body against a wall.
  double m_min = std::numeric_limits<double>::infinity(), eps_min = m_min;
  for (std::size_t i = 0; i < b_.size(); ++i)
    if (b_.inv_mass[i] > 0) {
      m_min = std::min(m_min, b_.mass[i]);
      eps_min = std::min(eps_min, shapes_[static_cast<std::size_t>(b_.shape[i])].margin);
    }
  dt_critical_ = std::numeric_limits<double>::infinity();
  if (std::isfinite(m_min)) {
    const double k_wall = stiffness(m_min, eps_min), k_pair = stiffness(0.5 * m_min, 2 * eps_min);
    dt_critical_ = std::min(std::sqrt(m_min / k_wall), std::sqrt(0.5 * m_min / k_pair));
  }
  if (s_.dt > 0.3 * dt_critical_ && !s_.allow_large_dt) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "dt = %.4g s exceeds 0.3 of the critical time step %.4g s (sqrt(m*/k) of the lightest "
                  "contact): use dt <= %.4g s, or set force_dt = true in [simulation]",
                  s_.dt, dt_critical_, 0.3 * dt_critical_);
    throw Error(buf);
  }
  // Packed world triangles and vertices, laid out once.
  tri_begin_.assign(b_.size() + 1, 0);
  vert_begin_.assign(b_.size() + 1, 0);
  for (std::size_t i = 0; i < b_.size(); ++i) {
    const MeshShape& sh = shapes_[static_cast<std::size_t>(b_.shape[i])];
    tri_begin_[i + 1] = tri_begin_[i] + (sh.mesh.triangles.size() + narrowphase::kBatch - 1) / narrowphase::kBatch *
                                            narrowphase::kBatch;
    vert_begin_[i + 1] = vert_begin_[i] + sh.mesh.vertices.size();
  }
  world_.resize(tri_begin_.back());
  for (auto* v : {&centre_x_, &centre_y_, &centre_z_}) v->assign(tri_begin_.back(), 0.0);
  for (auto* v : {&vx_, &vy_, &vz_}) v->assign(vert_begin_.back(), 0.0);
  reach_.assign(b_.size(), 0.0);
  for (auto* v : {&mx_, &my_, &mz_, &mreach_}) v->assign(b_.size(), 0.0);
  scratch_.resize(static_cast<std::size_t>(thread_count()));
  worker_pairs_.resize(static_cast<std::size_t>(thread_count()));
  update_world_triangles();
  compute_forces();
  // Bodies that start intersecting (surfaces at distance 0, or a vertex behind a wall) would
  // be pushed apart by the full margin force at once: refuse them, naming both.
  for (const Contact& c : contacts_) {
    const double margin_a = shapes_[static_cast<std::size_t>(b_.shape[c.a])].margin;
    const bool plane = c.b > std::numeric_limits<std::uint32_t>::max() - s_.walls.size();
    if (plane && c.depth > margin_a)
      throw Error(body_name(b_, c.a) + " starts behind " +
                  s_.walls[std::numeric_limits<std::uint32_t>::max() - c.b].label);
    if (!plane && c.depth >= margin_a + shapes_[static_cast<std::size_t>(b_.shape[c.b])].margin)
      throw Error(body_name(b_, c.a) + " and " + body_name(b_, c.b) + " intersect at the start");
  }
}

void MeshEngine::restore(State st) {
  const RigidBodies& n = st.bodies;
  if (n.size() != b_.size()) throw Error("the state has " + std::to_string(n.size()) + " bodies, this scene " + std::to_string(b_.size()));
  if (n.shape != b_.shape || n.material != b_.material || n.id != b_.id)
    throw Error("the state's bodies have other ids, shapes or materials than this scene's");
  // Masses and inertias follow from the shapes and materials: a state that differs is damaged.
  if (n.mass != b_.mass || n.inv_mass != b_.inv_mass || n.i1 != b_.i1 || n.i2 != b_.i2 || n.i3 != b_.i3)
    throw Error("the state's bodies have other masses or inertias than this scene's");
  for (const auto* a : {&n.x, &n.y, &n.z, &n.vx, &n.vy, &n.vz, &n.qw, &n.qx, &n.qy, &n.qz, &n.lx, &n.ly, &n.lz, &n.fx,
                        &n.fy, &n.fz, &n.tx, &n.ty, &n.tz})
    if (!all_finite(*a)) throw Error("the state holds a position, orientation, momentum or force that is not finite");
  for (std::size_t i = 0; i < n.size(); ++i)
    if (!(n.qw[i] * n.qw[i] + n.qx[i] * n.qx[i] + n.qy[i] * n.qy[i] + n.qz[i] * n.qz[i] > 0.5))
      throw Error(body_name(n, i) + ": the state's orientation is not a unit quaternion");
  if (!std::isfinite(st.time) || st.time < 0.0) throw Error("the state's time is not a finite number >= 0");
  for (const Contact& c : st.contacts) {
    const bool plane = c.b > std::numeric_limits<std::uint32_t>::max() - s_.walls.size();
    if (c.a >= n.size() || (!plane && (c.b >= n.size() || c.b <= c.a)))
      throw Error("the state holds a contact of bodies " + std::to_string(c.a) + " and " + std::to_string(c.b) +
                  ", which this scene does not have");
    for (double v : {c.point[0], c.point[1], c.point[2], c.normal[0], c.normal[1], c.normal[2], c.depth, c.spring[0],
                     c.spring[1], c.spring[2]})
      if (!std::isfinite(v)) throw Error("the state holds a contact with a number that is not finite");
  }
  const RigidBodies forces = st.bodies;  // the state's forces are the ones to go on with
  b_ = std::move(st.bodies);
  step_ = st.step;
  time_ = st.time;
  for (std::size_t k = 0; k < motions_.size(); ++k) spin_[k] = motions_[k].at(time_).angular_velocity;
  note_layout_change();
  check_bodies();  // centres inside the domain
  update_world_triangles();
  if (!std::isfinite(st.dissipated)) throw Error("the state's dissipated energy is not a finite number");
  // The contacts and their statistics from the state's springs, advanced by nothing; then the
  // state's contacts and forces as they were (the springs' next step starts from them).
  contacts_ = st.contacts;
  compute_forces(false);
  contacts_ = std::move(st.contacts);
  stats_.dissipated = st.dissipated;
  b_.fx = forces.fx, b_.fy = forces.fy, b_.fz = forces.fz, b_.tx = forces.tx, b_.ty = forces.ty, b_.tz = forces.tz;
}

void MeshEngine::compute_coefficients() {
  const std::size_t nm = s_.materials.size();
  damping_.assign((nm + 1) * (nm + 1), 0.0);
  friction_.assign((nm + 1) * (nm + 1), 0.0);
  for (std::size_t i = 0; i <= nm; ++i)
    for (std::size_t j = 0; j <= nm; ++j) {
      if (i == nm && j == nm) continue;
      const Material& a = s_.materials[i < nm ? i : j];
      const Material* b = i < nm && j < nm ? &s_.materials[j] : nullptr;
      const PairCoefficients c = pair_coefficients(ContactLaw::kLinear, a, b);
      damping_[i * (nm + 1) + j] = c.damping;
      friction_[i * (nm + 1) + j] = c.friction;
    }
}

void MeshEngine::set_active(std::size_t body, bool active) {
  if (body >= b_.size()) throw Error("no body " + std::to_string(body));
  if (b_.inv_mass[body] > 0) throw Error(body_name(b_, body) + ": only walls (fixed bodies) are taken out or put back");
  active_[body] = active ? 1 : 0;
  note_layout_change();
}

void MeshEngine::set_plane_active(std::size_t wall, bool active) {
  if (wall >= s_.walls.size()) throw Error("no plane wall " + std::to_string(wall));
  plane_active_[wall] = active ? 1 : 0;
}

void MeshEngine::set_material(std::size_t index, const Material& m) {
  if (index >= s_.materials.size()) throw Error("no material " + std::to_string(index));
  const Material& old = s_.materials[index];
  if (m.density != old.density || m.youngs_modulus != old.youngs_modulus || m.poisson_ratio != old.poisson_ratio)
    throw Error("material " + old.name + ": density and elastic constants cannot change during a run");
  s_.materials[index] = m;
  compute_coefficients();
}

void MeshEngine::set_up_motions() {
  motion_of_.assign(b_.size(), -1);
  for (const WallMotionOf& m : s_.wall_motions) {
    std::size_t i = 0;
    while (i < b_.size() && b_.id[i] != m.body_id) ++i;
    if (i == b_.size()) throw Error("a wall motion names body " + std::to_string(m.body_id) + ", which does not exist");
    const std::string who = body_name(b_, i);
    if (!shapes_[static_cast<std::size_t>(b_.shape[i])].wall)
      throw Error(who + ": only walls (fixed mesh bodies) have a prescribed motion");
    if (motion_of_[i] >= 0) throw Error(who + ": two prescribed motions");
    validate(m.motion, who);
    motion_of_[i] = static_cast<std::int32_t>(motions_.size());
    motions_.push_back(m.motion);
    const Vec3& sv = m.motion.surface_velocity;
    turning_.push_back(m.motion.turns() ? 1 : 0);
    surface_.push_back(sv[0] != 0 || sv[1] != 0 || sv[2] != 0 ? 1 : 0);
    if (turning_.back()) {
      // A turning wall is kept about its axis point: its own copy of the shape, shifted so
      // that the axis point is the body's position, about which it rotates.
      const Vec3 d = sub(m.motion.axis_point, {b_.x[i], b_.y[i], b_.z[i]});
      MeshShape sh = shapes_[static_cast<std::size_t>(b_.shape[i])];
      for (geometry::Vec3& v : sh.mesh.vertices) v = sub(v, d);
      sh.radius = geometry::bounding_radius(sh.mesh);
      triangle_spheres(sh);
      shapes_.push_back(std::move(sh));
      b_.shape[i] = static_cast<std::int32_t>(shapes_.size() - 1);
      b_.x[i] = m.motion.axis_point[0], b_.y[i] = m.motion.axis_point[1], b_.z[i] = m.motion.axis_point[2];
    }
    const Twist now = m.motion.at(time_);
    b_.vx[i] = now.velocity[0], b_.vy[i] = now.velocity[1], b_.vz[i] = now.velocity[2];
    spin_.push_back(now.angular_velocity);
  }
}

void MeshEngine::move_walls() {
  const double h = s_.dt;
  for (std::size_t i = 0; i < b_.size(); ++i) {
    if (b_.inv_mass[i] > 0) continue;
    const std::int32_t k = motion_of_[i];
    if (k < 0 || (!motions_[static_cast<std::size_t>(k)].scheduled() && !turning_[static_cast<std::size_t>(k)])) {
      b_.x[i] += h * b_.vx[i], b_.y[i] += h * b_.vy[i], b_.z[i] += h * b_.vz[i];  // a constant velocity
      continue;
    }
    // Midpoint velocities over the step (exact on each linear piece of a schedule), then the
    // velocities at its end, which the contacts of this step feel.
    const WallMotion& m = motions_[static_cast<std::size_t>(k)];
    const Twist mid = m.at(time_ + 0.5 * h), end = m.at(time_ + h);
    b_.x[i] += h * mid.velocity[0], b_.y[i] += h * mid.velocity[1], b_.z[i] += h * mid.velocity[2];
    if (turning_[static_cast<std::size_t>(k)]) {
      Quat q = multiply(rotation_over(mid.angular_velocity, h), {b_.qw[i], b_.qx[i], b_.qy[i], b_.qz[i]});
      const double qn = 1.0 / std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      b_.qw[i] = q[0] * qn, b_.qx[i] = q[1] * qn, b_.qy[i] = q[2] * qn, b_.qz[i] = q[3] * qn;
    }
    b_.vx[i] = end.velocity[0], b_.vy[i] = end.velocity[1], b_.vz[i] = end.velocity[2];
    spin_[static_cast<std::size_t>(k)] = end.angular_velocity;
  }
}

double MeshEngine::power(std::size_t i) const {
  const Vec3 w = angular_velocity(i);
  return -(b_.fx[i] * b_.vx[i] + b_.fy[i] * b_.vy[i] + b_.fz[i] * b_.vz[i] + b_.tx[i] * w[0] + b_.ty[i] * w[1] +
           b_.tz[i] * w[2]);
}

Vec3 MeshEngine::surface_velocity(std::size_t i, const Vec3& normal) const {
  if (!has_surface_velocity(i)) return {0, 0, 0};
  const Vec3& v = motions_[static_cast<std::size_t>(motion_of_[i])].surface_velocity;
  return sub(v, mul(normal, dot(v, normal) / dot(normal, normal)));
}

double MeshEngine::stiffness(double m_star, double margin_sum) const {
  if (s_.normal_stiffness > 0) return s_.normal_stiffness;
  const double half = 0.5 * margin_sum;
  return m_star * (s_.characteristic_speed / half) * (s_.characteristic_speed / half);
}

void MeshEngine::check_bodies() const {
  for (std::size_t i = 0; i < b_.size(); ++i) {
    const std::string who = body_name(b_, i);
    if (b_.shape[i] < 0 || b_.shape[i] >= static_cast<int>(shapes_.size())) throw Error(who + ": unknown shape");
    const MeshShape& sh = shapes_[static_cast<std::size_t>(b_.shape[i])];
    if (!sh.wall) {
      if (b_.material[i] < 0 || b_.material[i] >= static_cast<int>(s_.materials.size()))
        throw Error(who + ": unknown material");
      if (!(b_.mass[i] > 0)) throw Error(who + ": its material must have a positive density");
      if (!(sh.margin > 0) && s_.normal_stiffness <= 0)
        throw Error(who + ": shape " + sh.name + " needs a positive margin (contacts live in it)");
    }
    const double v[6] = {b_.x[i], b_.y[i], b_.z[i], b_.vx[i], b_.vy[i], b_.vz[i]};
    for (double c : v)
      if (!std::isfinite(c)) throw Error(who + ": position and velocity must be finite numbers");
    if (sh.wall) continue;
    for (int a = 0; a < 3; ++a) {
      const double c = v[a];
      if (c < s_.domain.min[static_cast<std::size_t>(a)] || c > s_.domain.max[static_cast<std::size_t>(a)])
        throw Error(who + ": centre outside the domain");
    }
  }
}

Vec3 MeshEngine::world_vertex(std::size_t i, std::size_t k) const {
  const std::size_t v = vert_begin_[i] + k;
  return {vx_[v], vy_[v], vz_[v]};
}

Vec3 MeshEngine::angular_velocity(std::size_t i) const {
  if (!(b_.inv_mass[i] > 0)) return motion_of_[i] >= 0 ? spin_[static_cast<std::size_t>(motion_of_[i])] : Vec3{0, 0, 0};
  const Quat q{b_.qw[i], b_.qx[i], b_.qy[i], b_.qz[i]};
  const Vec3 pi = rotate_back(q, {b_.lx[i], b_.ly[i], b_.lz[i]});
  return rotate(q, {pi[0] / b_.i1[i], pi[1] / b_.i2[i], pi[2] / b_.i3[i]});
}

std::array<Vec3, 2> MeshEngine::momentum() const {
  Vec3 p{}, l{};
  for (std::size_t i = 0; i < b_.size(); ++i) {
    if (!(b_.inv_mass[i] > 0)) continue;
    const Vec3 v{b_.vx[i], b_.vy[i], b_.vz[i]}, x{b_.x[i], b_.y[i], b_.z[i]};
    p = add(p, mul(v, b_.mass[i]));
    l = add(add(l, cross(x, mul(v, b_.mass[i]))), Vec3{b_.lx[i], b_.ly[i], b_.lz[i]});
  }
  return {p, l};
}

void MeshEngine::note_layout_change() {
  placed_.assign(b_.size(), 0);
  still_ = true;
  for (std::size_t i = 0; i < b_.size(); ++i)
    if (active_[i] && moves(i)) still_ = false;
  ++layout_version_;
}

void MeshEngine::update_world_triangles() {
  // A body whose triangles cannot move (a wall at rest) is placed once, not every step.
  parallel_for(b_.size(), [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) {
      if (placed_[i]) continue;
      if (!moves(i)) placed_[i] = 1;
      const MeshShape& sh = shapes_[static_cast<std::size_t>(b_.shape[i])];
      const Quat q{b_.qw[i], b_.qx[i], b_.qy[i], b_.qz[i]};
      const Vec3 x{b_.x[i], b_.y[i], b_.z[i]};
      const bool fixed_frame = sh.wall && !(motion_of_[i] >= 0 && turning_[static_cast<std::size_t>(motion_of_[i])]);
      for (std::size_t k = 0; k < sh.mesh.vertices.size(); ++k) {
        const Vec3 w = fixed_frame ? add(sh.mesh.vertices[k], x) : add(rotate(q, sh.mesh.vertices[k]), x);
        const std::size_t v = vert_begin_[i] + k;
        vx_[v] = w[0], vy_[v] = w[1], vz_[v] = w[2];
      }
      for (std::size_t t = 0; t < sh.mesh.triangles.size(); ++t) {
        const std::size_t slot = tri_begin_[i] + t;
        for (int c = 0; c < 3; ++c) {
          const std::size_t v = vert_begin_[i] + sh.mesh.triangles[t][static_cast<std::size_t>(c)];
          world_.coordinate(3 * c)[slot] = vx_[v];
          world_.coordinate(3 * c + 1)[slot] = vy_[v];
          world_.coordinate(3 * c + 2)[slot] = vz_[v];
        }
        const Vec3 m = fixed_frame ? add(sh.triangle_centre[t], x) : add(rotate(q, sh.triangle_centre[t]), x);
        centre_x_[slot] = m[0], centre_y_[slot] = m[1], centre_z_[slot] = m[2];
      }
    }
  }, 16);
}

void MeshEngine::step() {
  start_step();
  finish_step();
}

void MeshEngine::start_step() {
  const double h = s_.dt, half = 0.5 * h;
  const std::size_t n = b_.size();
  move_walls();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(b_.inv_mass[i] > 0)) continue;  // walls: moved above
    const double im = b_.inv_mass[i];
    b_.vx[i] += half * im * b_.fx[i], b_.vy[i] += half * im * b_.fy[i], b_.vz[i] += half * im * b_.fz[i];
    b_.lx[i] += half * b_.tx[i], b_.ly[i] += half * b_.ty[i], b_.lz[i] += half * b_.tz[i];
    b_.x[i] += h * b_.vx[i], b_.y[i] += h * b_.vy[i], b_.z[i] += h * b_.vz[i];
    // Free rotation, split into exact rotations about the body axes: 1(h/2) 2(h/2) 3(h)
    // 2(h/2) 1(h/2) (Dullweber, Leimkuhler & McLachlan 1997): symplectic, time-reversible,
    // world angular momentum exactly conserved, energy error bounded.
    Quat q{b_.qw[i], b_.qx[i], b_.qy[i], b_.qz[i]};
    Vec3 pi = rotate_back(q, {b_.lx[i], b_.ly[i], b_.lz[i]});
    const double inertia[3] = {b_.i1[i], b_.i2[i], b_.i3[i]};
    auto sub_rotation = [&](int k, double t) {
      const double phi = t * pi[static_cast<std::size_t>(k)] / inertia[k];
      const double c = std::cos(phi), s = std::sin(phi);
      const std::size_t u = static_cast<std::size_t>((k + 1) % 3), v = static_cast<std::size_t>((k + 2) % 3);
      const double pu = pi[u], pv = pi[v];
      pi[u] = c * pu + s * pv;  // the world vector seen from a frame turned by +φ about axis k
      pi[v] = -s * pu + c * pv;
      Quat r{std::cos(0.5 * phi), 0, 0, 0};
      r[static_cast<std::size_t>(k) + 1] = std::sin(0.5 * phi);
      q = multiply(q, r);
    };
    sub_rotation(0, half);
    sub_rotation(1, half);
    sub_rotation(2, h);
    sub_rotation(1, half);
    sub_rotation(0, half);
    const double qn = 1.0 / std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    b_.qw[i] = q[0] * qn, b_.qx[i] = q[1] * qn, b_.qy[i] = q[2] * qn, b_.qz[i] = q[3] * qn;
  }
  update_world_triangles();
  compute_forces();
}

void MeshEngine::finish_step() {
  const double h = s_.dt, half = 0.5 * h;
  const std::size_t n = b_.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(b_.inv_mass[i] > 0)) continue;
    const double im = b_.inv_mass[i];
    b_.vx[i] += half * im * b_.fx[i], b_.vy[i] += half * im * b_.fy[i], b_.vz[i] += half * im * b_.fz[i];
    b_.lx[i] += half * b_.tx[i], b_.ly[i] += half * b_.ty[i], b_.lz[i] += half * b_.tz[i];
  }
  ++step_;
  time_ += h;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(b_.inv_mass[i] > 0)) continue;
    const double v2 = b_.vx[i] * b_.vx[i] + b_.vy[i] * b_.vy[i] + b_.vz[i] * b_.vz[i];
    if (!std::isfinite(v2) || v2 > s_.max_speed * s_.max_speed)
      throw Error(body_name(b_, i) + " blew up at step " + std::to_string(step_) +
                  " (speed not finite or above max_speed): reduce dt or check the materials");
    const double x[3] = {b_.x[i], b_.y[i], b_.z[i]};
    for (std::size_t a = 0; a < 3; ++a)
      if (x[a] < s_.domain.min[a] || x[a] > s_.domain.max[a])
        throw Error(body_name(b_, i) + " left the domain at step " + std::to_string(step_));
  }
}

}  // namespace cascade
