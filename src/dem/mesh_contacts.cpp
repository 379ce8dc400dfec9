// MeshSystem: contact detection (multilevel grid over bounding spheres, per-triangle pre-check,
// SIMD triangle distances), merged contact points and the forces, summed in pair order.
#include "mesh_engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/dem/contact_model.hpp"
#include "mesh_detail.hpp"

namespace cascade {

using mesh_detail::seconds_since;

namespace {

/// Keeps the deepest of contacts closer than `radius` to each other: several triangle pairs
/// report the same geometric contact (the triangles around a vertex or along an edge), and
/// counting it once per pair would multiply its force by the number of pairs.
void merge_contacts(std::vector<MeshEngine::Contact>& raw, std::vector<MeshEngine::Contact>& merged, double radius) {
  std::sort(raw.begin(), raw.end(), [](const auto& a, const auto& b) {
    if (a.depth != b.depth) return a.depth > b.depth;
    return a.point < b.point;  // a total order: the result does not depend on the input order
  });
  merged.clear();
  const double r2 = radius * radius;
  for (const auto& c : raw) {
    bool near = false;
    for (const auto& m : merged) {
      const Vec3 d = sub(c.point, m.point);
      if (dot(d, d) < r2) {
        near = true;
        break;
      }
    }
    if (!near) merged.push_back(c);
  }
}

}  // namespace

void MeshEngine::pair_contacts(std::uint32_t a, std::uint32_t b, int worker) {
  Scratch& sc = scratch_[static_cast<std::size_t>(worker)];
  const MeshShape& sa = shapes_[static_cast<std::size_t>(b_.shape[a])];
  const MeshShape& sb = shapes_[static_cast<std::size_t>(b_.shape[b])];
  const double margin = sa.margin + sb.margin;
  const Vec3 xa{b_.x[a], b_.y[a], b_.z[a]};
  // Pre-check, conservative and in SIMD: the exact distance from each body's centre to the
  // other's triangles. A point of a within the margin of b lies within R_a of a's centre, so
  // only b's triangles within R_a + margin of it can touch a (and the same the other way).
  const auto t0 = std::chrono::steady_clock::now();
  auto near_triangles = [&](std::uint32_t body, const MeshShape& s, const Vec3& centre, double reach,
                            std::vector<std::uint32_t>& sel) {
    sel.clear();
    narrowphase::point_to_many(centre.data(), world_.view(tri_begin_[body], s.mesh.triangles.size()), sc.point_distance);
    for (std::size_t t = 0; t < s.mesh.triangles.size(); ++t)
      if (sc.point_distance[t] <= reach) sel.push_back(static_cast<std::uint32_t>(tri_begin_[body] + t));
  };
  near_triangles(b, sb, xa, sa.radius + margin, sc.b_sel);
  if (!sc.b_sel.empty()) near_triangles(a, sa, {b_.x[b], b_.y[b], b_.z[b]}, sb.radius + margin, sc.a_sel);
  else sc.a_sel.clear();
  sc.pre_check += seconds_since(t0);
  if (sc.a_sel.empty() || sc.b_sel.empty()) return;

  const auto t1 = std::chrono::steady_clock::now();
  // The triangle pairs whose bounding spheres come within the margin, packed for one SIMD run.
  std::size_t count = 0;
  for (std::uint32_t ta : sc.a_sel)
    for (std::uint32_t tb : sc.b_sel) {
      const double dx = centre_x_[tb] - centre_x_[ta], dy = centre_y_[tb] - centre_y_[ta],
                   dz = centre_z_[tb] - centre_z_[ta];
      const double r = sa.triangle_radius[ta - tri_begin_[a]] + sb.triangle_radius[tb - tri_begin_[b]] + margin;
      if (dx * dx + dy * dy + dz * dz > r * r) continue;
      if (count == sc.a_tris.size()) {  // grow both, keeping what is packed
        const std::size_t grown = std::max<std::size_t>(64, 2 * count);
        sc.a_tris.reserve_grow(grown);
        sc.b_tris.reserve_grow(grown);
      }
      for (int k = 0; k < 9; ++k) {
        sc.a_tris.coordinate(k)[count] = world_.coordinate(k)[ta];
        sc.b_tris.coordinate(k)[count] = world_.coordinate(k)[tb];
      }
      ++count;
    }
  sc.raw.clear();
  sc.triangle_pairs += count;
  if (count > 0) {
    const narrowphase::TriangleView va = sc.a_tris.view(0, count), vb = sc.b_tris.view(0, count);
    narrowphase::pair_distances(va, vb, sc.out, {s_.method, true, {}});
  }
  const double size = sa.radius + sb.radius;
  for (std::size_t j = 0; j < count; ++j) {
    const double d = sc.out.distance[j];
    if (!(d < margin)) continue;
    const Vec3 p{sc.out.px[j], sc.out.py[j], sc.out.pz[j]}, q{sc.out.qx[j], sc.out.qy[j], sc.out.qz[j]};
    Vec3 n;
    if (d > 1e-12 * size) {
      n = mul(sub(p, q), 1.0 / d);
    } else {  // touching: the normal of b's triangle, outwards from b
      const narrowphase::Triangle tb = sc.b_tris.get(j);
      const Vec3 e1{tb.v[1][0] - tb.v[0][0], tb.v[1][1] - tb.v[0][1], tb.v[1][2] - tb.v[0][2]};
      const Vec3 e2{tb.v[2][0] - tb.v[0][0], tb.v[2][1] - tb.v[0][1], tb.v[2][2] - tb.v[0][2]};
      const Vec3 c = cross(e1, e2);
      n = mul(c, 1.0 / std::sqrt(dot(c, c)));
    }
    sc.raw.push_back({a, b, mul(add(p, q), 0.5), n, margin - d});
  }
  merge_contacts(sc.raw, sc.merged, margin);
  sc.triangles += seconds_since(t1);
}

void MeshEngine::wall_contacts(std::uint32_t a, int wall, int worker) {
  Scratch& sc = scratch_[static_cast<std::size_t>(worker)];
  const MeshShape& sa = shapes_[static_cast<std::size_t>(b_.shape[a])];
  const Wall& w = s_.walls[static_cast<std::size_t>(wall)];
  sc.raw.clear();
  // A convex or not, a body's closest points to a plane are vertices.
  for (std::size_t k = 0; k < sa.mesh.vertices.size(); ++k) {
    const Vec3 v = world_vertex(a, k);
    const double d = dot(w.normal, sub(v, w.point));
    if (d < sa.margin)
      sc.raw.push_back({a, std::numeric_limits<std::uint32_t>::max() - static_cast<std::uint32_t>(wall),
                        sub(v, mul(w.normal, 0.5 * d)), w.normal, sa.margin - d});
  }
  merge_contacts(sc.raw, sc.merged, sa.margin);
}

const MeshEngine::Contact* MeshEngine::previous(const Contact& c, double margin) const {
  // The last step's contacts of the same pair (sorted by pair); of those within the margin of
  // this one the nearest (the first of equals): a contact point moves far less than the margin
  // in a step, and two of one pair are at least the margin apart (merge_contacts).
  const auto range = std::equal_range(previous_.begin(), previous_.end(), c, [](const Contact& x, const Contact& y) {
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  const Contact* best = nullptr;
  double best_d2 = margin * margin;
  for (auto it = range.first; it != range.second; ++it) {
    const Vec3 d = sub(it->point, c.point);
    const double d2 = dot(d, d);
    if (d2 < best_d2) best_d2 = d2, best = &*it;
  }
  return best;
}

void MeshEngine::compute_forces(bool advance) {
  const std::size_t n = b_.size();
  // Last step's contacts, by pair, for the springs they carry (a restore: the state's).
  std::swap(previous_, contacts_);
  // (By pair, then point: an order of the contacts themselves, not of the workers that found
  // them; std::sort allocates nothing.)
  std::sort(previous_.begin(), previous_.end(), [](const Contact& x, const Contact& y) {
    if (x.a != y.a) return x.a < y.a;
    return x.b != y.b ? x.b < y.b : x.point < y.point;
  });
  // Broad phase: bounding spheres (radius + margin) through the multilevel grid.
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < n; ++i) {
    const MeshShape& s = shapes_[static_cast<std::size_t>(b_.shape[i])];
    reach_[i] = 2.0 * (s.radius + s.margin);
  }
  for (auto& wp : worker_pairs_) wp.clear();
  // Fixed mesh walls stay out of the grid (one huge reach would make every level scan its
  // whole box): each is paired with the moving bodies its bounding sphere reaches.
  moving_.clear();
  fixed_.clear();
  for (std::uint32_t i = 0; i < n; ++i)
    if (active_[i]) (b_.inv_mass[i] > 0 ? moving_ : fixed_).push_back(i);
  const std::size_t nm_bodies = moving_.size();
  for (std::size_t k = 0; k < nm_bodies; ++k) {
    const std::uint32_t i = moving_[k];
    mx_[k] = b_.x[i], my_[k] = b_.y[i], mz_[k] = b_.z[i], mreach_[k] = reach_[i];
  }
  for (std::uint32_t w : fixed_)
    for (std::uint32_t i : moving_) {
      const double dx = b_.x[i] - b_.x[w], dy = b_.y[i] - b_.y[w], dz = b_.z[i] - b_.z[w];
      const double reach = 0.5 * (reach_[i] + reach_[w]);
      if (dx * dx + dy * dy + dz * dz <= reach * reach) worker_pairs_[0].emplace_back(std::min(i, w), std::max(i, w));
    }
  if (nm_bodies > 1 && nm_bodies <= 32) {  // a handful of bodies: all pairs, cheaper than grids
    for (std::size_t k = 0; k < nm_bodies; ++k)
      for (std::size_t l = k + 1; l < nm_bodies; ++l) {
        const double dx = mx_[l] - mx_[k], dy = my_[l] - my_[k], dz = mz_[l] - mz_[k];
        const double reach = 0.5 * (mreach_[k] + mreach_[l]);
        if (dx * dx + dy * dy + dz * dz <= reach * reach) worker_pairs_[0].emplace_back(moving_[k], moving_[l]);
      }
  } else if (nm_bodies > 1) {
    MultilevelSpec spec;
    grid_.build({mx_.data(), nm_bodies}, {my_.data(), nm_bodies}, {mz_.data(), nm_bodies}, {mreach_.data(), nm_bodies},
                spec);
    grid_.for_each_pair_parallel([&](int w, const LevelPair& p) {
      const std::uint32_t i = moving_[std::min(p.i, p.j)], j = moving_[std::max(p.i, p.j)];
      worker_pairs_[static_cast<std::size_t>(w)].emplace_back(std::min(i, j), std::max(i, j));
    });
  }
  pairs_.clear();
  for (const auto& wp : worker_pairs_) pairs_.insert(pairs_.end(), wp.begin(), wp.end());
  std::sort(pairs_.begin(), pairs_.end());  // a fixed order: the same sums for any thread count
  wall_pairs_.clear();
  for (std::uint32_t i = 0; i < n; ++i) {
    if (!(b_.inv_mass[i] > 0)) continue;
    const MeshShape& s = shapes_[static_cast<std::size_t>(b_.shape[i])];
    for (std::size_t w = 0; w < s_.walls.size(); ++w) {
      if (!plane_active_[w]) continue;
      const Wall& wall = s_.walls[w];
      const double d = dot(wall.normal, sub({b_.x[i], b_.y[i], b_.z[i]}, wall.point));
      if (d < s.radius + s.margin) wall_pairs_.emplace_back(i, static_cast<int>(w));
    }
  }
  timings_.broad_phase += seconds_since(t0);
  timings_.body_pairs += pairs_.size();

  // Contacts and their forces per pair, concurrently; summed into the bodies in pair order.
  const std::size_t np = pairs_.size(), total = np + wall_pairs_.size();
  resize_with_slack(results_, total);
  for (Scratch& sc : scratch_) sc.contacts.clear();
  const std::size_t nm = s_.materials.size();
  const bool ledger = advance && s_.energy_ledger;
  parallel_for(total, [&](std::size_t begin, std::size_t end, int w) {
    Scratch& sc = scratch_[static_cast<std::size_t>(w)];
    for (std::size_t p = begin; p < end; ++p) {
      std::uint32_t a, b = 0;
      bool plane = p >= np;
      if (plane) {
        a = wall_pairs_[p - np].first;
        wall_contacts(a, wall_pairs_[p - np].second, w);
      } else {
        a = pairs_[p].first, b = pairs_[p].second;
        sc.merged.clear();
        pair_contacts(a, b, w);
      }
      PairResult& r = results_[p];
      r = PairResult{};
      r.contacts = static_cast<std::uint32_t>(sc.merged.size());
      if (sc.merged.empty()) continue;
      const MeshShape& sa = shapes_[static_cast<std::size_t>(b_.shape[a])];
      const int mat_a = b_.material[a];
      int mat_b = static_cast<int>(nm);
      double inv_m = b_.inv_mass[a], margin = sa.margin;
      Vec3 vb{}, wb{}, xb{};
      if (plane) {
        mat_b = s_.walls[static_cast<std::size_t>(wall_pairs_[p - np].second)].material;
        if (mat_b < 0) mat_b = static_cast<int>(nm);
      } else {
        inv_m += b_.inv_mass[b];
        margin += shapes_[static_cast<std::size_t>(b_.shape[b])].margin;
        if (b_.material[b] >= 0) mat_b = b_.material[b];
        vb = {b_.vx[b], b_.vy[b], b_.vz[b]};
        wb = angular_velocity(b);
        xb = {b_.x[b], b_.y[b], b_.z[b]};
      }
      const std::size_t ia = static_cast<std::size_t>(mat_a < 0 ? static_cast<int>(nm) : mat_a);
      const double m_star = 1.0 / inv_m;
      const double k = stiffness(m_star, margin);
      const std::size_t pair_material = ia * (nm + 1) + static_cast<std::size_t>(mat_b);
      // The sphere law's evaluator (contact_model.hpp) at each point: the linear spring k and
      // its dashpot, Mindlin's tangential spring (k_t = ratio k) with its history and the
      // Coulomb cone. The pair's stiffness is shared by its points in proportion to their
      // depth (the weight w: k and m* both scaled by w, so the dashpot is w D sqrt(k m*)): the
      // total force does not depend on how many points sample the contact, and a point
      // entering or leaving (depth 0) changes nothing abruptly.
      contact::Coefficients<double> law{};
      law.damping = damping_[pair_material];
      law.friction = friction_[pair_material];
      const Vec3 va{b_.vx[a], b_.vy[a], b_.vz[a]}, wa = angular_velocity(a), xa{b_.x[a], b_.y[a], b_.z[a]};
      double depth_sum = 0;
      for (const auto& c : sc.merged) depth_sum += c.depth;
      for (auto& c : sc.merged) {
        const double weight = c.depth / depth_sum;
        const Vec3 ra = sub(c.point, xa), rb = sub(c.point, xb);
        Vec3 v_rel = sub(add(va, cross(wa, ra)), plane ? Vec3{} : add(vb, cross(wb, rb)));
        if (has_surface_velocity(a)) v_rel = add(v_rel, surface_velocity(a, c.normal));  // a belt
        if (!plane && has_surface_velocity(b)) v_rel = sub(v_rel, surface_velocity(b, c.normal));
        contact::ContactPoint<double> in{};
        in.delta = c.depth;
        in.n = {-c.normal[0], -c.normal[1], -c.normal[2]};  // from a to b
        in.v_rel = {-v_rel[0], -v_rel[1], -v_rel[2]};       // b's point relative to a's
        in.w_rel = {0, 0, 0};
        in.m_star = weight * m_star;
        in.linear_kn = weight * k;
        const Contact* before = previous(c, margin);
        const contact::Lanes3<double> spring{before ? before->spring[0] : 0.0, before ? before->spring[1] : 0.0,
                                             before ? before->spring[2] : 0.0};
        constexpr ContactLaw kLinear = ContactLaw::kLinear;
        const double dt = advance ? s_.dt : 0.0;
        const auto out = ledger ? contact::evaluate<kLinear, false, true>(in, law, s_.tangential_ratio, dt, spring)
                                : contact::evaluate<kLinear, false, false>(in, law, s_.tangential_ratio, dt, spring);
        if (advance) c.spring = {out.spring.x, out.spring.y, out.spring.z};
        const Vec3 f{out.force.x, out.force.y, out.force.z};  // on a
        for (int d = 0; d < 3; ++d) r.force[d] += f[d];
        const Vec3 ta = cross(ra, f), tb = cross(rb, f);
        for (int d = 0; d < 3; ++d) r.torque_a[d] += ta[d], r.torque_b[d] -= tb[d];
        r.elastic += 0.5 * weight * k * c.depth * c.depth;
        r.max_depth = std::max(r.max_depth, c.depth);
        r.dissipated += out.dissipated;
      }
      sc.contacts.insert(sc.contacts.end(), sc.merged.begin(), sc.merged.end());
    }
  }, 4);

  // Sum in pair order (deterministic), then gravity.
  for (std::size_t i = 0; i < n; ++i) {
    b_.fx[i] = b_.mass[i] * s_.gravity[0], b_.fy[i] = b_.mass[i] * s_.gravity[1], b_.fz[i] = b_.mass[i] * s_.gravity[2];
    b_.tx[i] = b_.ty[i] = b_.tz[i] = 0;
  }
  MeshStats st;
  st.dissipated = stats_.dissipated;  // the ledger runs on
  for (std::size_t p = 0; p < total; ++p) {
    const PairResult& r = results_[p];
    if (r.contacts == 0) continue;
    const std::uint32_t a = p < np ? pairs_[p].first : wall_pairs_[p - np].first;
    b_.fx[a] += r.force[0], b_.fy[a] += r.force[1], b_.fz[a] += r.force[2];
    b_.tx[a] += r.torque_a[0], b_.ty[a] += r.torque_a[1], b_.tz[a] += r.torque_a[2];
    if (p < np) {
      const std::uint32_t b = pairs_[p].second;
      b_.fx[b] -= r.force[0], b_.fy[b] -= r.force[1], b_.fz[b] -= r.force[2];
      b_.tx[b] += r.torque_b[0], b_.ty[b] += r.torque_b[1], b_.tz[b] += r.torque_b[2];
    }
    st.contacts += r.contacts;
    st.elastic += r.elastic;
    st.dissipated += r.dissipated;
    st.max_overlap = std::max(st.max_overlap, r.max_depth);
  }
  contacts_.clear();
  for (Scratch& sc : scratch_) {
    contacts_.insert(contacts_.end(), sc.contacts.begin(), sc.contacts.end());
    timings_.pre_check += sc.pre_check, timings_.triangles += sc.triangles;
    timings_.triangle_pairs += sc.triangle_pairs;
    sc.pre_check = sc.triangles = 0, sc.triangle_pairs = 0;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!(b_.inv_mass[i] > 0)) continue;
    const Vec3 v{b_.vx[i], b_.vy[i], b_.vz[i]};
    st.kinetic += 0.5 * b_.mass[i] * dot(v, v);
    const Quat q{b_.qw[i], b_.qx[i], b_.qy[i], b_.qz[i]};
    const Vec3 pi = rotate_back(q, {b_.lx[i], b_.ly[i], b_.lz[i]});
    st.rotational += 0.5 * (pi[0] * pi[0] / b_.i1[i] + pi[1] * pi[1] / b_.i2[i] + pi[2] * pi[2] / b_.i3[i]);
    st.potential -= b_.mass[i] * dot(s_.gravity, {b_.x[i], b_.y[i], b_.z[i]});
  }
  stats_ = st;
}

}  // namespace cascade
