#include "sphere_body_engine.hpp"

#include <algorithm>
#include <memory>
#include <cmath>
#include <string>
#include <utility>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/dem/contact_model.hpp"
#include "cascade/narrowphase/point_triangle.hpp"
#include "dem_system_detail.hpp"

namespace cascade {

using narrowphase::TriangleFeature;

namespace {

// Contacts whose normals differ by less than this (cos ~37°) are the same contact moving
// over the surface: the spring carries over.
constexpr double kSameContact = 0.8;

// The order contacts are summed in: by sphere id, body, triangle (a contact's identity).
bool ordered(const SphereBodyContacts::Contact& a, const SphereBodyContacts::Contact& b) {
  if (a.sphere != b.sphere) return a.sphere < b.sphere;
  return a.body != b.body ? a.body < b.body : a.triangle < b.triangle;
}

}  // namespace

void SphereBodyEngine::place_triangles(const MeshEngine& bodies) {
  const RigidBodies& rb = bodies.bodies();
  std::size_t count = 0;
  for (std::size_t i = 0; i < rb.size(); ++i)
    if (bodies.active(i)) count += bodies.shapes()[static_cast<std::size_t>(rb.shape[i])].mesh.triangles.size();
  for (auto* a : {&ax_, &ay_, &az_, &bx_, &by_, &bz_, &cx_, &cy_, &cz_, &centre_x_, &centre_y_, &centre_z_, &reach_,
                  &lo_x_, &lo_y_, &lo_z_, &hi_x_, &hi_y_, &hi_z_})
    a->resize(count);
  tri_body_.resize(count);
  tri_index_.resize(count);
  std::size_t t = 0;
  for (std::size_t i = 0; i < rb.size(); ++i) {
    if (!bodies.active(i)) continue;  // a wall taken out
    const MeshShape& sh = bodies.shapes()[static_cast<std::size_t>(rb.shape[i])];
    for (std::size_t k = 0; k < sh.mesh.triangles.size(); ++k, ++t) {
      const auto& tri = sh.mesh.triangles[k];
      const Vec3 a = bodies.world_vertex(i, tri[0]), b = bodies.world_vertex(i, tri[1]), c = bodies.world_vertex(i, tri[2]);
      ax_[t] = a[0], ay_[t] = a[1], az_[t] = a[2];
      bx_[t] = b[0], by_[t] = b[1], bz_[t] = b[2];
      cx_[t] = c[0], cy_[t] = c[1], cz_[t] = c[2];
      const Vec3 m{(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0, (a[2] + b[2] + c[2]) / 3.0};
      centre_x_[t] = m[0], centre_y_[t] = m[1], centre_z_[t] = m[2];
      const double r = std::sqrt(std::max({dot(sub(a, m), sub(a, m)), dot(sub(b, m), sub(b, m)), dot(sub(c, m), sub(c, m))}));
      reach_[t] = r + sh.margin;
      lo_x_[t] = std::min({a[0], b[0], c[0]}) - sh.margin, hi_x_[t] = std::max({a[0], b[0], c[0]}) + sh.margin;
      lo_y_[t] = std::min({a[1], b[1], c[1]}) - sh.margin, hi_y_[t] = std::max({a[1], b[1], c[1]}) + sh.margin;
      lo_z_[t] = std::min({a[2], b[2], c[2]}) - sh.margin, hi_z_[t] = std::max({a[2], b[2], c[2]}) + sh.margin;
      tri_body_[t] = static_cast<std::uint32_t>(i);
      tri_index_[t] = static_cast<std::uint32_t>(k);
    }
  }
}

void SphereBodyEngine::reachable(const DemEngine& spheres, std::size_t s, double extra,
                                   std::vector<std::uint32_t>& out, const MeshEngine& bodies) const {
  // The bounding-sphere test, then the triangle's own distance (the per-step test with the
  // extra reach): only the triangles the sphere may touch before it moves `extra` / 2.
  const Particles& p = spheres.particles();
  const Vec3 x{p.x[s], p.y[s], p.z[s]};
  const double r = p.radius[s] + spheres.interaction_range() + extra;
  const std::vector<MeshShape>& shapes = bodies.shapes();
  const RigidBodies& rb = bodies.bodies();
  out.clear();
  for (const std::uint32_t t : bins_.at(x[0], x[1], x[2])) {
    const double reach = r + reach_[t];
    const double ex = centre_x_[t] - x[0], ey = centre_y_[t] - x[1], ez = centre_z_[t] - x[2];
    if (ex * ex + ey * ey + ez * ez > reach * reach) continue;
    const auto q = narrowphase::closest_on_triangle(x, {ax_[t], ay_[t], az_[t]}, {bx_[t], by_[t], bz_[t]},
                                                    {cx_[t], cy_[t], cz_[t]});
    const Vec3 d = sub(q.point, x);
    const double margin = shapes[static_cast<std::size_t>(rb.shape[tri_body_[t]])].margin;
    if (dot(d, d) < (r + margin) * (r + margin)) out.push_back(t);
  }
}

bool SphereBodyEngine::vertices_within(double distance) const {
  const double limit2 = distance * distance;
  const std::size_t nt = ax_.size();
  if (found_ax_.size() != nt) return false;
  for (std::size_t t = 0; t < nt; ++t) {
    auto moved2 = [&](double x, double y, double z, double x0, double y0, double z0) {
      return (x - x0) * (x - x0) + (y - y0) * (y - y0) + (z - z0) * (z - z0);
    };
    if (moved2(ax_[t], ay_[t], az_[t], found_ax_[t], found_ay_[t], found_az_[t]) > limit2 ||
        moved2(bx_[t], by_[t], bz_[t], found_bx_[t], found_by_[t], found_bz_[t]) > limit2 ||
        moved2(cx_[t], cy_[t], cz_[t], found_cx_[t], found_cy_[t], found_cz_[t]) > limit2)
      return false;
  }
  return true;
}

void SphereBodyEngine::build_candidates(const DemEngine& spheres, const MeshEngine& bodies) {
  // Counted, then written, both in parallel: the rows in slot order whatever the threads.
  const std::size_t n = spheres.owned_count();
  const double skin = spheres.skin();
  reach_scratch_.resize(static_cast<std::size_t>(thread_count()));
  candidate_begin_.assign(n + 1, 0);
  parallel_for(n, [&](std::size_t b, std::size_t e, int w) {
    std::vector<std::uint32_t>& tmp = reach_scratch_[static_cast<std::size_t>(w)];
    for (std::size_t s = b; s < e; ++s) {
      reachable(spheres, s, skin, tmp, bodies);
      candidate_begin_[s + 1] = static_cast<std::uint32_t>(tmp.size());
    }
  });
  for (std::size_t s = 0; s < n; ++s) candidate_begin_[s + 1] += candidate_begin_[s];
  candidates_.resize(candidate_begin_[n]);
  parallel_for(n, [&](std::size_t b, std::size_t e, int w) {
    std::vector<std::uint32_t>& tmp = reach_scratch_[static_cast<std::size_t>(w)];
    for (std::size_t s = b; s < e; ++s) {
      reachable(spheres, s, skin, tmp, bodies);
      std::copy(tmp.begin(), tmp.end(), candidates_.begin() + candidate_begin_[s]);
    }
  });
}

void SphereBodyEngine::sphere_contacts(const DemEngine& spheres, const MeshEngine& bodies, std::size_t s,
                                         std::span<const std::uint32_t> triangles, std::vector<Candidate>& near,
                                         std::vector<Found>& out) const {
  const Particles& p = spheres.particles();
  const Vec3 x{p.x[s], p.y[s], p.z[s]};
  const double r = p.radius[s], range = spheres.interaction_range();
  const std::vector<MeshShape>& shapes = bodies.shapes();
  const RigidBodies& rb = bodies.bodies();
  // The triangles whose grown bounding sphere reaches the sphere, by (body, triangle).
  near.clear();
  for (const std::uint32_t t : triangles) {
    const double reach = r + reach_[t] + range;
    const double ex = centre_x_[t] - x[0], ey = centre_y_[t] - x[1], ez = centre_z_[t] - x[2];
    if (ex * ex + ey * ey + ez * ez > reach * reach) continue;
    Candidate c;
    c.body = tri_body_[t], c.triangle = tri_index_[t];
    const auto q = narrowphase::closest_on_triangle(x, {ax_[t], ay_[t], az_[t]}, {bx_[t], by_[t], bz_[t]},
                                                    {cx_[t], cy_[t], cz_[t]});
    const MeshShape& sh = shapes[static_cast<std::size_t>(rb.shape[c.body])];
    const Vec3 d = sub(q.point, x);
    c.distance = std::sqrt(dot(d, d));
    if (!(c.distance < r + sh.margin + range)) continue;  // (range: a liquid bridge's reach)
    c.closest = q.point;
    c.feature = q.feature;
    const auto& tri = sh.mesh.triangles[c.triangle];
    auto edge = [&](int a, int b) { c.u = std::min(tri[a], tri[b]), c.v = std::max(tri[a], tri[b]); };
    switch (q.feature) {
      case TriangleFeature::kVertexA: c.u = c.v = tri[0]; break;
      case TriangleFeature::kVertexB: c.u = c.v = tri[1]; break;
      case TriangleFeature::kVertexC: c.u = c.v = tri[2]; break;
      case TriangleFeature::kEdgeAB: edge(0, 1); break;
      case TriangleFeature::kEdgeBC: edge(1, 2); break;
      case TriangleFeature::kEdgeCA: edge(2, 0); break;
      case TriangleFeature::kFace: c.u = c.v = 0; break;
    }
    near.push_back(c);
  }
  std::sort(near.begin(), near.end(), [](const Candidate& a, const Candidate& b) {
    return a.body != b.body ? a.body < b.body : a.triangle < b.triangle;
  });
  // The feature rule: one geometric contact is seen by every triangle around its edge or
  // vertex; it counts once, and not at all where a triangle around it is touched on its face
  // (or, for a vertex, on an edge through it): that triangle's contact is the real one.
  auto has_vertex = [&](const Candidate& c, std::uint32_t vertex) {
    const MeshShape& sh = shapes[static_cast<std::size_t>(rb.shape[c.body])];
    const auto& tri = sh.mesh.triangles[c.triangle];
    return tri[0] == vertex || tri[1] == vertex || tri[2] == vertex;
  };
  for (std::size_t k = 0; k < near.size(); ++k) {
    const Candidate& c = near[k];
    const bool face = c.feature == TriangleFeature::kFace;
    const bool vertex = !face && c.u == c.v;
    bool keep = true;
    for (std::size_t m = 0; m < near.size() && keep && !face; ++m) {
      if (m == k || near[m].body != c.body) continue;
      const Candidate& o = near[m];
      const bool o_face = o.feature == TriangleFeature::kFace, o_vertex = !o_face && o.u == o.v;
      if (!vertex) {  // an edge: dropped for a face contact on a triangle through it, or the same edge seen earlier
        if (o_face && has_vertex(o, c.u) && has_vertex(o, c.v)) keep = false;
        if (!o_face && !o_vertex && o.u == c.u && o.v == c.v && m < k) keep = false;
      } else {  // a vertex: dropped for a face or an edge contact through it, or the same vertex seen earlier
        if (o_face && has_vertex(o, c.u)) keep = false;
        if (!o_face && !o_vertex && (o.u == c.u || o.v == c.u)) keep = false;
        if (o_vertex && o.u == c.u && m < k) keep = false;
      }
    }
    if (!keep) continue;
    const MeshShape& sh = shapes[static_cast<std::size_t>(rb.shape[c.body])];
    Contact out_c;
    out_c.sphere = p.id[s], out_c.body = c.body, out_c.triangle = c.triangle;
    Vec3 n{};
    double overlap = 0;
    const bool closed = !sh.wall;
    const Vec3 a = bodies.world_vertex(c.body, sh.mesh.triangles[c.triangle][0]);
    const Vec3 b = bodies.world_vertex(c.body, sh.mesh.triangles[c.triangle][1]);
    const Vec3 cc = bodies.world_vertex(c.body, sh.mesh.triangles[c.triangle][2]);
    const Vec3 face_normal_raw = cross(sub(b, a), sub(cc, a));
    const double face_len = std::sqrt(dot(face_normal_raw, face_normal_raw));
    const Vec3 outward = face_len > 0 ? Vec3{face_normal_raw[0] / face_len, face_normal_raw[1] / face_len,
                                             face_normal_raw[2] / face_len}
                                      : Vec3{0, 0, 1};
    if (face && closed) {
      // A closed body's face pushes along its outward normal, even when the centre has sunk
      // behind it.
      const double height = dot(sub(x, a), outward);
      n = {-outward[0], -outward[1], -outward[2]};
      overlap = r + sh.margin - height;
    } else if (c.distance > 1e-12 * r) {
      const Vec3 d = sub(c.closest, x);
      n = {d[0] / c.distance, d[1] / c.distance, d[2] / c.distance};
      overlap = r + sh.margin - c.distance;
    } else {  // the centre on the surface of a wall: push along its normal
      n = {-outward[0], -outward[1], -outward[2]};
      overlap = r + sh.margin;
    }
    if (!(overlap > -range)) continue;
    out_c.normal = n;
    out_c.overlap = overlap;
    out_c.point = {x[0] + r * n[0], x[1] + r * n[1], x[2] + r * n[2]};
    out.push_back({out_c, static_cast<std::uint32_t>(s)});
  }
}

const SphereBodyContacts::Contact* SphereBodyEngine::previous(const Contact& c) const {
  auto key_less = [](const Contact& a, const Contact& b) { return a.sphere != b.sphere ? a.sphere < b.sphere : a.body < b.body; };
  auto range = std::equal_range(previous_.begin(), previous_.end(), c, key_less);
  const Contact* best = nullptr;
  double best_dot = kSameContact;
  for (auto it = range.first; it != range.second; ++it) {
    const double d = dot(it->normal, c.normal);
    if (d > best_dot) best_dot = d, best = &*it;
  }
  return best;
}

void SphereBodyEngine::add_forces(DemEngine& spheres, MeshEngine& bodies, double dt) {
  std::swap(previous_, contacts_);
  contacts_.clear();
  stats_ = Stats{0, 0, 0, stats_.dissipated};  // the ledger runs on
  if (spheres.settings().energy_ledger) surface_power_.assign(bodies.bodies().size(), 0.0);  // keeps its capacity
  const std::size_t n = spheres.owned_count();
  double r_max = 0;
  const Particles& p = spheres.particles();
  for (std::size_t s = 0; s < n; ++s) r_max = std::max(r_max, p.radius[s]);
  r_max += spheres.interaction_range();  // how far from a triangle a centre may still feel it
  // Each sphere's candidates (the triangles within its reach plus the skin) serve while no
  // sphere has moved half a skin since they were found (the neighbour list's version) and no
  // vertex half a skin (moving bodies: a drum turns a half skin in hundreds of steps).
  const bool still = bodies.still();
  const double skin = spheres.skin(), bin_grow = r_max + 2.0 * skin;
  bool fresh = candidates_ok_ && candidates_version_ == spheres.list_version() &&
               candidates_layout_ == bodies.layout_version() && candidates_reach_ == bin_grow;
  // Still bodies keep the triangles of a placement made while they were still.
  if (!still || !placed_still_) place_triangles(bodies);
  placed_still_ = still;
  if (fresh && !still) fresh = vertices_within(0.5 * skin);
  if (!fresh) {
    // The candidates come from bins of each triangle's box grown by the radius and two skins;
    // they serve while every box grown by the radius and one skin (the candidates' reach) stays
    // inside its binned box.
    bool rebuild = !(cached_ && bodies.layout_version() == cached_layout_ && bin_grow == cached_reach_);
    if (rebuild && still) place_triangles(bodies);  // (a wall taken out or put back)
    const std::size_t nt = tri_body_.size();
    const double need = r_max + skin;
    for (std::size_t t = 0; t < nt && !rebuild; ++t)
      rebuild = lo_x_[t] - need < bin_lo_x_[t] || lo_y_[t] - need < bin_lo_y_[t] || lo_z_[t] - need < bin_lo_z_[t] ||
                hi_x_[t] + need > bin_hi_x_[t] || hi_y_[t] + need > bin_hi_y_[t] || hi_z_[t] + need > bin_hi_z_[t];
    if (rebuild) {
      for (auto [from, to] : {std::pair{&lo_x_, &bin_lo_x_}, {&lo_y_, &bin_lo_y_}, {&lo_z_, &bin_lo_z_}}) {
        to->resize(nt);
        for (std::size_t t = 0; t < nt; ++t) (*to)[t] = (*from)[t] - bin_grow;
      }
      for (auto [from, to] : {std::pair{&hi_x_, &bin_hi_x_}, {&hi_y_, &bin_hi_y_}, {&hi_z_, &bin_hi_z_}}) {
        to->resize(nt);
        for (std::size_t t = 0; t < nt; ++t) (*to)[t] = (*from)[t] + bin_grow;
      }
      bins_.build({bin_lo_x_.data(), nt}, {bin_lo_y_.data(), nt}, {bin_lo_z_.data(), nt}, {bin_hi_x_.data(), nt},
                  {bin_hi_y_.data(), nt}, {bin_hi_z_.data(), nt}, 2.0 * bin_grow > 0 ? 2.0 * bin_grow : 1.0);
      cached_ = true, cached_layout_ = bodies.layout_version(), cached_reach_ = bin_grow;
    }
    if (!tri_body_.empty() && n > 0) build_candidates(spheres, bodies);
    candidates_ok_ = !tri_body_.empty() && n > 0;
    candidates_version_ = spheres.list_version();
    candidates_layout_ = bodies.layout_version(), candidates_reach_ = bin_grow;
    for (auto [now, then] : {std::pair{&ax_, &found_ax_}, {&ay_, &found_ay_}, {&az_, &found_az_}, {&bx_, &found_bx_},
                             {&by_, &found_by_}, {&bz_, &found_bz_}, {&cx_, &found_cx_}, {&cy_, &found_cy_}, {&cz_, &found_cz_}})
      then->assign(now->begin(), now->end());
  }
  if (tri_body_.empty() || n == 0) return;
  const int workers = thread_count();
  near_.resize(static_cast<std::size_t>(workers));
  found_.resize(static_cast<std::size_t>(workers));
  for (auto& f : found_) f.clear();
  // The same triangles pass the tests below however the candidates were found (they hold every
  // one within reach): the contacts, and so the results, do not depend on it.
  parallel_for(n, [&](std::size_t b, std::size_t e, int w) {
    for (std::size_t s = b; s < e; ++s) {
      const std::span<const std::uint32_t> triangles(candidates_.data() + candidate_begin_[s],
                                                     candidate_begin_[s + 1] - candidate_begin_[s]);
      sphere_contacts(spheres, bodies, s, triangles, near_[static_cast<std::size_t>(w)], found_[static_cast<std::size_t>(w)]);
    }
  });
  merged_.clear();
  for (const auto& f : found_) merged_.insert(merged_.end(), f.begin(), f.end());
  // Summed in an order of ids, not of storage slots: the same on any thread count and after a restart.
  std::sort(merged_.begin(), merged_.end(), [](const Found& a, const Found& b) { return ordered(a.contact, b.contact); });
  if (merged_.empty()) return;

  const RigidBodies& rb = bodies.bodies();
  DemSystem::ForceArrays f = spheres.coupled_forces();
  const ContactLaw law = spheres.settings().law;
  const LinearStiffness& linear = spheres.settings().linear;
  const bool ledger = spheres.settings().energy_ledger;
  contacts_.resize(merged_.size());
  for (std::size_t k = 0; k < merged_.size(); ++k) {
    Contact& c = contacts_[k];
    c = merged_[k].contact;
    const std::size_t s = merged_[k].slot;
    const Vec3 xb{rb.x[c.body], rb.y[c.body], rb.z[c.body]};
    const Vec3 wb = bodies.angular_velocity(c.body);
    const Vec3 lever_b = sub(c.point, xb);
    const Vec3 spin_b = cross(wb, lever_b);
    Vec3 vb{rb.vx[c.body] + spin_b[0], rb.vy[c.body] + spin_b[1], rb.vz[c.body] + spin_b[2]};
    Vec3 belt{0, 0, 0};
    if (bodies.has_surface_velocity(c.body)) vb = add(vb, belt = bodies.surface_velocity(c.body, c.normal));  // a belt
    const double r = p.radius[s];
    const Vec3 ws{p.wx[s], p.wy[s], p.wz[s]};
    const Vec3 spin_s = cross(ws, {r * c.normal[0], r * c.normal[1], r * c.normal[2]});
    const Vec3 vs{p.vx[s] + spin_s[0], p.vy[s] + spin_s[1], p.vz[s] + spin_s[2]};
    contact::ContactPoint<double> in;
    in.delta = c.overlap;
    in.n = {c.normal[0], c.normal[1], c.normal[2]};
    in.v_rel = {vb[0] - vs[0], vb[1] - vs[1], vb[2] - vs[2]};
    in.w_rel = {ws[0] - wb[0], ws[1] - wb[1], ws[2] - wb[2]};
    in.r_star = r;
    in.m_star = 1.0 / (p.inv_mass[s] + rb.inv_mass[c.body]);
    in.lever_a = r;
    in.lever_b = 0.0;  // the body's torque follows from the contact point (below)
    in.inv_inertia_sum = p.inv_inertia[s];
    const PairCoefficients& pc = spheres.contact_coefficients(p.material[s], rb.material[c.body]);
    const Contact* before = previous(c);
    c.spring = before ? before->spring : Vec3{0, 0, 0};
    const auto out = dem_detail::contact_force(law, linear, pc, in, c.spring.data(), dt, ledger);  // advances c.spring
    f.fx[s] += out.force.x, f.fy[s] += out.force.y, f.fz[s] += out.force.z;
    c.force = {out.force.x, out.force.y, out.force.z};
    f.tx[s] += out.torque_a.x, f.ty[s] += out.torque_a.y, f.tz[s] += out.torque_a.z;
    const Vec3 on_body{-out.force.x, -out.force.y, -out.force.z};
    const Vec3 moment = cross(lever_b, on_body);
    bodies.add_force(c.body, on_body, {moment[0] + out.torque_b.x, moment[1] + out.torque_b.y, moment[2] + out.torque_b.z});
    if (ledger) {
      stats_.dissipated += out.dissipated;  // in the contacts' order: by ids
      surface_power_[c.body] += out.force.x * belt[0] + out.force.y * belt[1] + out.force.z * belt[2];
    }
    if (!(c.overlap > 0.0)) continue;  // apart (a bridge, a neck): not counted as a contact
    ++stats_.contacts;
    stats_.max_overlap = std::max(stats_.max_overlap, c.overlap);
    stats_.elastic += contact_elastic_energy(law, linear, pc, c.overlap, in.r_star, in.m_star);
  }
}

void SphereBodyEngine::restore(std::vector<Contact> contacts, double dissipated) {
  if (!std::isfinite(dissipated)) throw Error("checkpoint: the sphere–body contacts' dissipated energy is not a finite number");
  stats_.dissipated = dissipated;
  for (const Contact& c : contacts)
    for (double v : {c.spring[0], c.spring[1], c.spring[2], c.normal[0], c.normal[1], c.normal[2], c.overlap})
      if (!std::isfinite(v))
        throw Error("checkpoint: the sphere–body contact of sphere " + std::to_string(c.sphere) + " and body " +
                    std::to_string(c.body) + " holds a number that is not finite");
  std::sort(contacts.begin(), contacts.end(), ordered);
  contacts_ = std::move(contacts);
}

// SphereBodyContacts: the public face, each call handed to its engine.
SphereBodyContacts::SphereBodyContacts() : e_(std::make_unique<SphereBodyEngine>()) {}
SphereBodyContacts::SphereBodyContacts(SphereBodyContacts&&) noexcept = default;
SphereBodyContacts& SphereBodyContacts::operator=(SphereBodyContacts&&) noexcept = default;
SphereBodyContacts::~SphereBodyContacts() = default;
void SphereBodyContacts::add_forces(DemSystem& spheres, MeshSystem& bodies, double dt) {
  e_->add_forces(*spheres.e_, *bodies.e_, dt);
}
const std::vector<SphereBodyContacts::Contact>& SphereBodyContacts::contacts() const { return e_->contacts(); }
SphereBodyContacts::Stats SphereBodyContacts::stats() const { return e_->stats(); }
double SphereBodyContacts::surface_power(std::size_t body) const { return e_->surface_power(body); }
void SphereBodyContacts::restore(std::vector<Contact> contacts, double dissipated) {
  e_->restore(std::move(contacts), dissipated);
}
void SphereBodyContacts::forget(std::span<const std::uint32_t> spheres) { e_->forget(spheres); }

}  // namespace cascade
