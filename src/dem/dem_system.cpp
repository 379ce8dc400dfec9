#include "cascade/dem/dem_system.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>

#include "cascade/core/balanced_chunks.hpp"
#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "contact_batch.hpp"

namespace cascade {

namespace {

std::string vec_text(double a, double b, double c) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g)", a, b, c);
  return buf;
}

// The top bit of a neighbour-list entry is set while its spring may be non-zero (clear: the
// spring is exactly zero). An entry that does not touch then costs the row scan its 4 bytes,
// not 4 + the spring's 24: at 6 entries per sphere that is most of the scan's memory traffic.
constexpr std::uint32_t kSpringSet = 0x80000000u;
constexpr std::uint32_t partner_of(std::uint32_t entry) { return entry & ~kSpringSet; }

constexpr std::size_t kShareBlock = 64;  // shares a worker takes from the store at a time
constexpr std::size_t kStoreCheck = 1000;  // steps between looks at the share store's size (give_back_shares)
constexpr std::uint32_t kNoShare = 0xffffffffu;  // a batch lane whose partner is a ghost

// The scalar law: contact_model.hpp's evaluate with V = double, dispatched on the law at run
// time (the batched kernels take it as a template argument). One source for the scalar and
// the SIMD evaluation, so both give the same bits.
contact::ContactForces<double> contact_force(ContactLaw law, const LinearStiffness& linear, const PairCoefficients& pc,
                                             const contact::ContactPoint<double>& in, double* xi, double dt) {
  const auto c = contact::Coefficients<double>::of(pc);
  const contact::Lanes3<double> spring{xi[0], xi[1], xi[2]};
  const auto out = law == ContactLaw::kHertzMindlin
                       ? contact::evaluate<ContactLaw::kHertzMindlin, true>(in, c, linear.tangential_ratio, dt, spring)
                       : contact::evaluate<ContactLaw::kLinear, true>(in, c, linear.tangential_ratio, dt, spring);
  xi[0] = out.spring.x, xi[1] = out.spring.y, xi[2] = out.spring.z;
  return out;
}

double elastic_energy(ContactLaw law, const LinearStiffness& linear, const PairCoefficients& c,
                      double delta, double r_star, double m_star) {
  if (law == ContactLaw::kHertzMindlin)
    return 0.4 * (4.0 / 3.0) * c.e_star * std::sqrt(r_star) * std::pow(delta, 2.5);
  return 0.5 * linear_normal_stiffness(linear, c, r_star, m_star) * delta * delta;
}

void check_material(const Material& m, std::size_t index) {
  const std::string who = "material " + std::to_string(index) + " ('" + m.name + "')";
  auto positive = [&](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw Error(who + ": " + what + " must be a positive number");
  };
  positive(m.density, "density");
  positive(m.youngs_modulus, "youngs_modulus");
  if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5))
    throw Error(who + ": poisson_ratio must lie in (-1, 0.5)");
  if (!(m.restitution > 0.0 && m.restitution <= 1.0))
    throw Error(who + ": restitution must lie in (0, 1]");
  if (!(m.friction >= 0.0) || !std::isfinite(m.friction))
    throw Error(who + ": friction must be a number >= 0");
  if (!(m.rolling_friction >= 0.0) || !std::isfinite(m.rolling_friction))
    throw Error(who + ": rolling_friction must be a number >= 0");
}

}  // namespace

void Particles::add(std::uint32_t pid, double r, const Material& m, int material_index,
                    Vec3 position, Vec3 velocity, Vec3 spin) {
  const double mass = m.density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  x.push_back(position[0]), y.push_back(position[1]), z.push_back(position[2]);
  vx.push_back(velocity[0]), vy.push_back(velocity[1]), vz.push_back(velocity[2]);
  wx.push_back(spin[0]), wy.push_back(spin[1]), wz.push_back(spin[2]);
  for (auto* f : {&fx, &fy, &fz, &tx, &ty, &tz}) f->push_back(0.0);
  radius.push_back(r);
  inv_mass.push_back(1.0 / mass);
  inv_inertia.push_back(1.0 / (0.4 * mass * r * r));
  id.push_back(pid);
  material.push_back(material_index);
}

void Particles::copy_slot(std::size_t from, std::size_t to) {
  for_each_array(*this, [&](AlignedVector<double>& a) { a[to] = a[from]; });
  id[to] = id[from];
  material[to] = material[from];
}

void Particles::append(const Particles& other, std::size_t i) {
  for (auto member : kParticleArrays) (this->*member).push_back((other.*member)[i]);
  id.push_back(other.id[i]);
  material.push_back(other.material[i]);
}

void Particles::truncate(std::size_t n) {
  for_each_array(*this, [&](AlignedVector<double>& a) { a.resize(n); });
  id.resize(n);
  material.resize(n);
}

DemSystem::DemSystem(DemSettings settings, Particles particles, Halo* halo)
    : s_(std::move(settings)), p_(std::move(particles)), halo_(halo) {
  if (halo_ && s_.strategy == ForceStrategy::kPairs)
    throw Error("[parallel] strategy = \"pairs\" needs the whole neighbour list in one process; use \"spatial\" "
                "with more than one process");
  if (!(s_.dt > 0.0) || !std::isfinite(s_.dt)) throw Error("dt must be a positive number");
  if (s_.materials.empty()) throw Error("at least one material is needed");
  for (std::size_t m = 0; m < s_.materials.size(); ++m) check_material(s_.materials[m], m);
  for (int a = 0; a < 3; ++a) {
    if (!(s_.domain.max[a] > s_.domain.min[a]))
      throw Error("domain: max must be greater than min on every axis");
    period_[a] = s_.periodic[a] ? s_.domain.max[a] - s_.domain.min[a] : 0.0;
    inv_period_[a] = s_.periodic[a] ? 1.0 / period_[a] : 0.0;
  }
  any_periodic_ = s_.periodic[0] || s_.periodic[1] || s_.periodic[2];
  for (std::size_t w = 0; w < s_.walls.size(); ++w) {
    Wall& wall = s_.walls[w];
    const double len = std::sqrt(dot(wall.normal.data(), wall.normal.data()));
    if (!(len > 0.0) || !std::isfinite(len)) throw Error(wall.label + ": the normal must be a non-zero vector");
    for (double& v : wall.normal) v /= len;
    if (wall.material >= static_cast<int>(s_.materials.size()))
      throw Error(wall.label + ": unknown material");
  }
  nm_ = s_.materials.size();
  coefficients_.resize((nm_ + 1) * (nm_ + 1));
  for (std::size_t a = 0; a <= nm_; ++a)
    for (std::size_t b = 0; b <= nm_; ++b) {
      if (a == nm_ && b == nm_) continue;
      const Material& ma = s_.materials[a == nm_ ? b : a];
      const Material* mb = (a == nm_ || b == nm_) ? nullptr : &s_.materials[b];
      coefficients_[a * (nm_ + 1) + b] = pair_coefficients(s_.law, ma, mb);
      any_rolling_ = any_rolling_ || coefficients_[a * (nm_ + 1) + b].rolling_friction > 0.0;
    }
  check_particles();

  max_radius_ = 0.0;
  double min_radius = std::numeric_limits<double>::infinity();
  for (double r : p_.radius) max_radius_ = std::max(max_radius_, r), min_radius = std::min(min_radius, r);
  // Default skin from the smallest spheres: a skin sized for the large ones would give every
  // small sphere dozens of list entries in a polydisperse packing.
  skin_ = s_.skin > 0.0 ? s_.skin : 0.3 * (p_.size() > 0 ? min_radius : 1.0);
  if (s_.rebuild_every_step) skin_ = 1e-9 * (p_.size() > 0 ? min_radius : 1.0);  // lists of current contacts
  // The reference positions are floats: rebuild once a particle may have moved half the skin,
  // less what rounding the references can hide (|x - float(x)| <= |x| 2^-24 on each axis).
  double rounding2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double e = std::max(std::abs(s_.domain.min[a]), std::abs(s_.domain.max[a])) * 0x1p-24;
    rounding2 += e * e;
  }
  const double limit = 0.5 * skin_ - std::sqrt(rounding2);
  move_limit2_ = limit > 0.0 ? limit * limit : -1.0;  // -1: every step (a domain huge against the skin)
  for (int a = 0; a < 3; ++a)
    if (s_.periodic[a] && 2.0 * (2.0 * max_radius_ + skin_) > s_.domain.max[a] - s_.domain.min[a])
      throw Error("domain: a periodic extent must be at least twice the largest diameter plus the skin");

  // Critical time step over all particles (and their contacts with themselves and rigid walls);
  // the deepest a particle would sink into a rigid floor under its own weight.
  dt_critical_ = std::numeric_limits<double>::infinity();
  const double g = std::sqrt(dot(s_.gravity.data(), s_.gravity.data()));
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const Material& m = s_.materials[static_cast<std::size_t>(p_.material[i])];
    const double r = p_.radius[i], mass = 1.0 / p_.inv_mass[i];
    const PairCoefficients& floor = coefficients(p_.material[i], static_cast<int>(nm_));
    const double sink = s_.law == ContactLaw::kHertzMindlin
                            ? std::pow(3.0 * mass * g / (4.0 * floor.e_star * std::sqrt(r)), 2.0 / 3.0)
                            : mass * g / linear_normal_stiffness(s_.linear, floor, r, mass);
    if (sink / r > rest_overlap_.fraction) rest_overlap_ = {sink / r, p_.id[i]};
    if (s_.law == ContactLaw::kHertzMindlin) {
      dt_critical_ = std::min(dt_critical_, rayleigh_time_step(r, m));
    } else {
      const int mi = p_.material[i];
      const double k_pp = linear_normal_stiffness(s_.linear, coefficients(mi, mi), 0.5 * r, 0.5 * mass);
      const double k_pw = linear_normal_stiffness(s_.linear, coefficients(mi, static_cast<int>(nm_)), r, mass);
      dt_critical_ = std::min({dt_critical_, std::sqrt(0.5 * mass / k_pp), std::sqrt(mass / k_pw)});
    }
  }
  if (s_.dt > 0.3 * dt_critical_ && !s_.allow_large_dt) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "dt = %.4g s exceeds 0.3 of the critical time step %.4g s (%s): use dt <= %.4g s, "
                  "or set force_dt = true in [simulation]",
                  s_.dt, dt_critical_,
                  s_.law == ContactLaw::kHertzMindlin ? "Rayleigh" : "sqrt(m*/k)", 0.3 * dt_critical_);
    throw Error(buf);
  }
  check_walls_at_start();
  n_own_ = n_total_ = p_.size();
  if (halo_) {
    // Every process was given all particles: keep the owned ones (the rebuild fetches ghosts).
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n_own_; ++i)
      if (halo_->owns(p_.x[i], p_.y[i], p_.z[i])) p_.copy_slot(i, kept++);
    n_own_ = kept;
    p_.truncate(kept);
  }
  // The arrays were grown particle by particle (up to 2x the size), or hold every process's
  // particles: keep exactly what is used.
  for_each_array(p_, [](AlignedVector<double>& a) { a.shrink_to_fit(); });
  p_.id.shrink_to_fit();
  p_.material.shrink_to_fit();
  rebuild(false);
  compute_forces();
  finish_forces();
}

void DemSystem::give_back_shares() {
  // The share store after a peak of contacts (an impact) holds far more than the pile now
  // needs: past twice the most any step since the last look took, it is given back (the
  // factor two keeps a steady pile from giving back and taking again).
  const std::size_t blocks = kShareBlock * static_cast<std::size_t>(thread_count());
  if (shares_.capacity() / 6 > 2 * (share_peak_ + blocks)) AlignedVector<double>(6 * (share_peak_ + share_peak_ / 8 + blocks)).swap(shares_);
  share_peak_ = 0;
  steps_since_store_check_ = 0;
}

void DemSystem::finish_forces() {
  if (!shares_pending_) return;
  parallel_for(n_own_, [&](std::size_t b, std::size_t e, int) { add_shares(b, e); });
  shares_pending_ = false;
}

void DemSystem::check_particles() const {
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::string who = "particle " + std::to_string(p_.id[i]);
    if (p_.id[i] >= kWallTag) throw Error(who + ": ids must be below 2^31");
    const double r = p_.radius[i];
    if (!(r > 0.0) || !std::isfinite(r)) throw Error(who + ": radius must be a positive number");
    if (!(p_.inv_mass[i] > 0.0) || !std::isfinite(p_.inv_mass[i]) || !(p_.inv_inertia[i] > 0.0) ||
        !std::isfinite(p_.inv_inertia[i]))
      throw Error(who + ": mass and moment of inertia must be positive numbers");
    if (p_.material[i] < 0 || p_.material[i] >= static_cast<int>(s_.materials.size()))
      throw Error(who + ": unknown material");
    const double pos[3] = {p_.x[i], p_.y[i], p_.z[i]};
    const double vel[6] = {p_.vx[i], p_.vy[i], p_.vz[i], p_.wx[i], p_.wy[i], p_.wz[i]};
    for (double v : vel)
      if (!std::isfinite(v)) throw Error(who + ": velocity and angular velocity must be finite");
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(pos[a])) throw Error(who + ": position must be finite");
      if (!s_.periodic[a] && (pos[a] < s_.domain.min[a] || pos[a] > s_.domain.max[a]))
        throw Error(who + ": position " + vec_text(pos[0], pos[1], pos[2]) + " is outside the domain");
    }
  }
  if (n >= kSpringSet) throw Error("too many particles (at most 2^31 - 1)");
  std::vector<std::uint32_t> ids(p_.id);  // springs and shares follow ids: each must be one particle's
  std::sort(ids.begin(), ids.end());
  const auto twin = std::adjacent_find(ids.begin(), ids.end());
  if (twin != ids.end()) throw Error("particle " + std::to_string(*twin) + ": the id is given to two particles");
}

void DemSystem::check_walls_at_start() const {
  // A particle behind a plane, or deep in one, is a mistake in the scene: left to run it is
  // launched at tens of m/s, or leaves the domain with no hint. A touch (a lattice laid on
  // the floor, a pile restarted) is fine: up to kStartOverlap of the radius.
  constexpr double kStartOverlap = 0.02;
  for (const Wall& w : s_.walls)
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const double d = (p_.x[i] - w.point[0]) * w.normal[0] + (p_.y[i] - w.point[1]) * w.normal[1] +
                       (p_.z[i] - w.point[2]) * w.normal[2];  // the centre's height over the plane
      const double r = p_.radius[i];
      char buf[512];
      if (d < 0.0) {
        std::snprintf(buf, sizeof buf,
                      "particle %u: its centre %s is %.4g m behind %s (particles live on the side the normal %s "
                      "points to: is the normal, or the particle, on the wrong side?)",
                      p_.id[i], vec_text(p_.x[i], p_.y[i], p_.z[i]).c_str(), -d, w.label.c_str(),
                      vec_text(w.normal[0], w.normal[1], w.normal[2]).c_str());
        throw Error(buf);
      }
      if (r - d > kStartOverlap * r) {
        std::snprintf(buf, sizeof buf,
                      "particle %u overlaps %s by %.4g m, %.0f %% of its radius, at the start (at most %.0f %%: "
                      "move the particle, its generator's region or the wall)",
                      p_.id[i], w.label.c_str(), r - d, 100.0 * (r - d) / r, 100.0 * kStartOverlap);
        throw Error(buf);
      }
    }
}

void DemSystem::keep_history() {
  // The springs that are set (contacts), one compact row per owned slot: particle partners by
  // id (each spring as the pair's owner, the lower id, sees it, in the rows of both particles:
  // whichever of them a process owns after the rebuild finds it), then walls tagged
  // kWallTag | wall.
  hist_.clear();
  for (std::size_t i = 0; i < n_own_; ++i) {
    for (std::uint32_t q = rev_begin_[i]; q < rev_begin_[i + 1]; ++q) hist_.keep(p_.id[owner_[rev_[q]]], &xi_[3 * std::size_t{rev_[q]}]);
    for (std::uint32_t k = nbr_begin_[i]; k < nbr_begin_[i + 1]; ++k) hist_.keep(p_.id[partner_of(nbr_[k])], &xi_[3 * std::size_t{k}]);
    for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k) hist_.keep(kWallTag | wall_[k], &wall_xi_[3 * std::size_t{k}]);
    hist_.end_row();
  }
}

void DemSystem::broadphase_positions() {
  // Ghosts keep their wrapped positions (the forces take the minimum image, as one process
  // does); the broad phase sees the image nearest this sub-domain on the periodic axes that
  // are split between processes.
  const std::size_t n = p_.size();
  const Box box = halo_->owned_box();
  const std::array<bool, 3> spans = halo_->spans();
  AlignedVector<double>* out[3] = {&bx_, &by_, &bz_};
  const AlignedVector<double>* in[3] = {&p_.x, &p_.y, &p_.z};
  for (int a = 0; a < 3; ++a) {
    resize_for_overwrite(*out[a], n);
    std::copy_n(in[a]->data(), n, out[a]->data());
    if (!s_.periodic[a] || spans[a]) continue;
    const double mid = 0.5 * (box.min[a] + box.max[a]);
    for (std::size_t g = n_own_; g < n; ++g) {
      double& v = (*out[a])[g];
      v -= period_[a] * std::nearbyint((v - mid) * inv_period_[a]);
    }
  }
}

void DemSystem::rebuild(bool carry) {
  const std::size_t nw = s_.walls.size();
  // The old spring of the particle now in slot i (it was at index o) with `key`, or none.
  auto carried = [&](std::uint32_t o, std::uint32_t key, double* xi) {
    for (std::uint32_t q = hist_.begin[o]; q < hist_.begin[o + 1]; ++q)
      if (hist_.key[q] == key) {
        std::copy_n(&hist_.xi[3 * std::size_t{q}], 3, xi);
        return;
      }
  };

  GridSpec spec;
  spec.cell_size = 2.0 * max_radius_ + skin_;
  spec.domain = s_.domain;
  spec.periodic = s_.periodic;
  const double* gx = p_.x.data();
  const double* gy = p_.y.data();
  const double* gz = p_.z.data();
  if (halo_) {
    // Drop the ghosts, send and receive migrants and fresh ghosts; the grid covers this
    // sub-domain and its ghost layer (the whole axis where this process holds it all).
    p_.truncate(n_own_);
    if (!carry) hist_.clear(), hist_.begin.assign(n_own_ + 1, 0);
    const double width = spec.cell_size;
    halo_->exchange(p_, n_own_, hist_, width);
    const Box box = halo_->owned_box();
    const std::array<bool, 3> spans = halo_->spans();
    Box local = s_.domain;
    for (int a = 0; a < 3; ++a) {
      if (spans[a]) continue;
      local.min[a] = std::max(box.min[a] - width, s_.periodic[a] ? -1e300 : s_.domain.min[a]);
      local.max[a] = std::min(box.max[a] + width, s_.periodic[a] ? 1e300 : s_.domain.max[a]);
      spec.periodic[a] = false;
    }
    spec.domain = local;
    broadphase_positions();
    gx = bx_.data(), gy = by_.data(), gz = bz_.data();
  }
  const std::size_t n = p_.size();
  const std::size_t n_own = halo_ ? n_own_ : n;
  n_own_ = n_own;
  // On the axes that do not wrap, the grid covers only where the particles are now (a pile in
  // the lower half of its box: half the cells), which is all the list needs.
  if (n > 0) {
    const Box around = bounding_box({gx, n}, {gy, n}, {gz, n});
    Box box = *spec.domain;
    for (int a = 0; a < 3; ++a) {
      if (spec.periodic[a]) continue;
      box.min[a] = std::max(box.min[a], around.min[a]), box.max[a] = std::min(box.max[a], around.max[a]);
      if (!(box.max[a] >= box.min[a])) box.max[a] = box.min[a];  // (all outside: clamped anyway)
    }
    spec.domain = box;
  }
  grid_.build({gx, n}, {gy, n}, {gz, n}, spec);

  // Reorder every per-particle array into grid order: neighbours become neighbours in memory.
  // With a halo the owned particles come first (in grid order), then the ghosts.
  const std::uint32_t* order = grid_.sorted_order().data();
  const std::uint32_t* from = order;  // new slot s holds the particle that was at from[s]
  if (halo_) {
    from_.resize(n);
    slot_.resize(n);
    std::size_t owned = 0, ghost = n_own;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t s = order[k] < n_own ? owned++ : ghost++;
      from_[s] = order[k];
      slot_[k] = static_cast<std::uint32_t>(s);
    }
    from = from_.data();
  }
  // The scratch is the springs' array: their values are in hist_ now (keep_history, or the
  // exchange), and it is refilled below; it holds 3 doubles per list entry, so once a list
  // exists it is long enough (8 bytes per particle less than a scratch of its own). Before the
  // first list, and while its capacity is below one double per particle (sparse lists),
  // scratch_ stands in. Capacities only grow, so neither allocates again once xi_ serves.
  double* scratch;
  if (xi_.capacity() >= n) {
    if (xi_.size() < n) xi_.resize(n);  // within the capacity
    scratch = xi_.data();
  } else {
    scratch_.resize(n);
    scratch = scratch_.data();
  }
  for_each_array(p_, [&](AlignedVector<double>& a) {
    for (std::size_t k = 0; k < n; ++k) scratch[k] = a[from[k]];
    std::copy_n(scratch, n, a.begin());
  });
  // Ids and materials through the same scratch (32-bit integers are exact in a double).
  for (std::size_t k = 0; k < n; ++k) scratch[k] = p_.id[from[k]];
  for (std::size_t k = 0; k < n; ++k) p_.id[k] = static_cast<std::uint32_t>(scratch[k]);
  for (std::size_t k = 0; k < n; ++k) scratch[k] = p_.material[from[k]];
  for (std::size_t k = 0; k < n; ++k) p_.material[k] = static_cast<std::int32_t>(scratch[k]);
  if (halo_) halo_->renumber({from, n});

  // Half neighbour list: every pair within r_i + r_j + skin once, in the row of its lower id
  // (the pair's owner), each row in ascending partner id; with a halo ghosts have rows too, for
  // their owned partners (a pair across processes is evaluated on both, the same way). Which
  // side holds a pair depends on ids only, so the force sums, in id order, are the same
  // whichever broad phase found the pairs, however the particles are stored and however the
  // domain is split between processes.
  const double* r = p_.radius.data();
  const double skin = skin_;
  const std::uint32_t* id = p_.id.data();
  const std::uint32_t* slot = halo_ ? slot_.data() : nullptr;  // grid slot -> slot (null: the same)
  auto listed = [id, n_own](std::uint32_t i, std::uint32_t j) { return id[i] < id[j] && (i < n_own || j < n_own); };
  nbr_begin_.assign(n + 1, 0);
  std::uint32_t* begin = nbr_begin_.data();
  if (s_.broadphase == BroadPhase::kUniform) {
    // Two passes over the grid (count, then fill), written in place at the exact size; all
    // partners of one particle come from the same worker.
    auto at = [slot](std::uint32_t k) { return slot ? slot[k] : k; };
    grid_.for_each_neighbor(spec.cell_size, [&](int, const PairGeometry& q) {
      const std::uint32_t i = at(q.i), j = at(q.j);
      const double reach = r[i] + r[j] + skin;
      if (q.r2 <= reach * reach && listed(i, j)) ++begin[i + 1];
    });
    for (std::size_t i = 0; i < n; ++i) begin[i + 1] += begin[i];
    resize_with_slack(nbr_, begin[n]);
    std::uint32_t* list = nbr_.data();
    grid_.for_each_neighbor(spec.cell_size, [&](int, const PairGeometry& q) {
      const std::uint32_t i = at(q.i), j = at(q.j);
      const double reach = r[i] + r[j] + skin;
      if (q.r2 <= reach * reach && listed(i, j)) list[begin[i]++] = j;
    });
  } else {
    // The multilevel grid finds each pair once (reach = 2 r + skin: neighbours within
    // r_i + r_j + skin); per-worker lists, then into the lower id's row.
    resize_for_overwrite(reach_, n);
    for (std::size_t i = 0; i < n; ++i) reach_[i] = 2.0 * r[i] + skin;
    MultilevelSpec ms;
    ms.domain = *spec.domain;
    ms.periodic = spec.periodic;
    ms.ratio = s_.level_ratio;
    ms.max_levels = s_.max_levels;
    if (halo_) broadphase_positions();  // in the new order
    const double* mx = halo_ ? bx_.data() : p_.x.data();
    const double* my = halo_ ? by_.data() : p_.y.data();
    const double* mz = halo_ ? bz_.data() : p_.z.data();
    multilevel_.build({mx, n}, {my, n}, {mz, n}, std::span<const double>(reach_.data(), n), ms);
    const int workers = thread_count();
    worker_pairs_.resize(static_cast<std::size_t>(workers));
    for (auto& w : worker_pairs_) w.clear();
    multilevel_.for_each_pair_parallel([&](int w, const LevelPair& q) {
      worker_pairs_[static_cast<std::size_t>(w)].push_back({q.i, q.j});
    });
    for (const auto& w : worker_pairs_)
      for (const auto& [a, b] : w) {
        if (listed(a, b)) ++begin[a + 1];
        if (listed(b, a)) ++begin[b + 1];
      }
    for (std::size_t i = 0; i < n; ++i) begin[i + 1] += begin[i];
    resize_with_slack(nbr_, begin[n]);
    std::uint32_t* list = nbr_.data();
    for (const auto& w : worker_pairs_)
      for (const auto& [a, b] : w) {
        if (listed(a, b)) list[begin[a]++] = b;
        if (listed(b, a)) list[begin[b]++] = a;
      }
  }
  for (std::size_t i = n; i > 0; --i) begin[i] = begin[i - 1];  // the fill advanced each start
  begin[0] = 0;
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i)
      std::sort(nbr_.begin() + begin[i], nbr_.begin() + begin[i + 1],
                [id](std::uint32_t u, std::uint32_t v) { return id[u] < id[v]; });
  });
  // Each entry's owner (the force pass runs over entries), and the reverse list, each row in
  // ascending owner id.
  const std::size_t entries = nbr_.size();
  resize_with_slack(owner_, entries);
  resize_with_slack(share_at_, entries);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = begin[i]; k < begin[i + 1]; ++k) owner_[k] = static_cast<std::uint32_t>(i);
  rev_begin_.assign(n_own + 1, 0);
  has_share_.assign(n_own, 0);
  std::uint32_t* rbegin = rev_begin_.data();
  for (std::size_t k = 0; k < entries; ++k)
    if (nbr_[k] < n_own) ++rbegin[nbr_[k] + 1];
  for (std::size_t i = 0; i < n_own; ++i) rbegin[i + 1] += rbegin[i];
  resize_with_slack(rev_, rbegin[n_own]);
  for (std::size_t k = 0; k < entries; ++k)
    if (nbr_[k] < n_own) rev_[rbegin[nbr_[k]]++] = static_cast<std::uint32_t>(k);
  for (std::size_t i = n_own; i > 0; --i) rbegin[i] = rbegin[i - 1];
  rbegin[0] = 0;
  const std::uint32_t* owner = owner_.data();
  parallel_for(n_own, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i)
      std::sort(rev_.begin() + rbegin[i], rev_.begin() + rbegin[i + 1],
                [id, owner](std::uint32_t u, std::uint32_t v) { return id[owner[u]] < id[owner[v]]; });
  });
  resize_with_slack(xi_, entries * 3);
  std::fill(xi_.begin(), xi_.end(), 0.0);
  if (xi_.capacity() >= n && scratch_.capacity() > 0) std::vector<double>().swap(scratch_);  // xi_ serves from now on
  if (carry) {
    // The springs are kept as the pair's owner sees them, in both particles' rows of hist_: a
    // ghost's row finds its spring in the owned partner's.
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        for (std::uint32_t k = nbr_begin_[i]; k < nbr_begin_[i + 1]; ++k) {
          double* xi = &xi_[3 * std::size_t{k}];
          const std::uint32_t j = nbr_[k];
          if (i < n_own)
            carried(from[i], id[j], xi);  // from[i]: the index particle i had before the reordering
          else
            carried(from[j], id[i], xi);
          if ((std::bit_cast<std::uint64_t>(xi[0]) | std::bit_cast<std::uint64_t>(xi[1]) |
               std::bit_cast<std::uint64_t>(xi[2])) != 0)
            nbr_[k] |= kSpringSet;
        }
      }
    });
  }
  // Wall candidates: walls within r + skin of a particle (walls do not move, and no particle
  // moves more than skin / 2 before the next rebuild).
  wall_begin_.assign(n_own + 1, 0);
  wall_.clear();
  for (std::size_t i = 0; i < n_own; ++i) {
    for (std::size_t w = 0; w < nw; ++w) {
      const Wall& wall = s_.walls[w];
      const double dist = (p_.x[i] - wall.point[0]) * wall.normal[0] + (p_.y[i] - wall.point[1]) * wall.normal[1] +
                          (p_.z[i] - wall.point[2]) * wall.normal[2];
      if (dist < p_.radius[i] + skin_) wall_.push_back(static_cast<std::uint32_t>(w));
    }
    wall_begin_[i + 1] = static_cast<std::uint32_t>(wall_.size());
  }
  near_wall_.clear();
  for (std::size_t i = 0; i < n_own; ++i)
    if (wall_begin_[i] != wall_begin_[i + 1]) near_wall_.push_back(static_cast<std::uint32_t>(i));
  resize_with_slack(wall_xi_, wall_.size() * 3);
  std::fill(wall_xi_.begin(), wall_xi_.end(), 0.0);
  if (carry) {
    for (std::size_t i = 0; i < n_own; ++i)
      for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k)
        carried(from[i], kWallTag | wall_[k], &wall_xi_[3 * std::size_t{k}]);
  }
  x0_.resize(n_own), y0_.resize(n_own), z0_.resize(n_own);
  for (std::size_t i = 0; i < n_own; ++i)
    x0_[i] = static_cast<float>(p_.x[i]), y0_[i] = static_cast<float>(p_.y[i]), z0_[i] = static_cast<float>(p_.z[i]);
  give_back_shares();
  prepare_pair_strategy();
  ++rebuilds_;
}

namespace {

// What a particle contact reads besides the positions, as plain pointers: through the
// Particles references the compiler would reload every array's address after each store.
struct ContactArrays {
  const double *vx, *vy, *vz, *wx, *wy, *wz, *radius, *inv_mass, *inv_inertia;
  const std::int32_t* material;
  explicit ContactArrays(const Particles& p)
      : vx(p.vx.data()), vy(p.vy.data()), vz(p.vz.data()), wx(p.wx.data()), wy(p.wy.data()), wz(p.wz.data()),
        radius(p.radius.data()), inv_mass(p.inv_mass.data()), inv_inertia(p.inv_inertia.data()),
        material(p.material.data()) {}
};

// The contact of owner i and partner j that touch (d = x_j - x_i, minimum image, d2 = |d|²),
// with i's force and torque and j's torque (torque_b); advances the spring xi by dt.
[[gnu::noinline]] contact::ContactForces<double> particle_contact(const ContactArrays& a, std::size_t i, std::size_t j,
                                                                  const double* d, double d2, const PairCoefficients& c,
                                                                  ContactLaw law, const LinearStiffness& lin,
                                                                  double* xi, double dt) {
  contact::ContactPoint<double> in = contact::sphere_pair<double>(
      {d[0], d[1], d[2]}, d2, {a.vx[i], a.vy[i], a.vz[i]}, {a.wx[i], a.wy[i], a.wz[i]}, a.radius[i], a.inv_mass[i],
      a.inv_inertia[i], {a.vx[j], a.vy[j], a.vz[j]}, {a.wx[j], a.wy[j], a.wz[j]}, a.radius[j], a.inv_mass[j],
      a.inv_inertia[j]);
  in.linear_kn = law == ContactLaw::kLinear ? linear_normal_stiffness(lin, c, in.r_star, in.m_star) : 0.0;
  return contact_force(law, lin, c, in, xi, dt);
}

}  // namespace

void DemSystem::wall_contacts(std::size_t i, double* f, double* t) {
  const Particles& p = p_;
  const double ri = p.radius[i];
  for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k) {
    const Wall& wall = s_.walls[wall_[k]];
    const double rel[3] = {p.x[i] - wall.point[0], p.y[i] - wall.point[1], p.z[i] - wall.point[2]};
    const double dist = dot(rel, wall.normal.data());
    double* xi = &wall_xi_[3 * std::size_t{k}];
    const double overlap = ri - dist;
    if (!(overlap > 0.0)) {
      xi[0] = xi[1] = xi[2] = 0.0;
      continue;
    }
    contact::ContactPoint<double> in = contact::sphere_on_fixed<double>(
        overlap, {wall.normal[0], wall.normal[1], wall.normal[2]}, {p.vx[i], p.vy[i], p.vz[i]},
        {p.wx[i], p.wy[i], p.wz[i]}, ri, p.inv_mass[i], p.inv_inertia[i]);
    const PairCoefficients& c = coefficients(p.material[i], wall.material >= 0 ? wall.material : static_cast<int>(nm_));
    in.linear_kn = s_.law == ContactLaw::kLinear ? linear_normal_stiffness(s_.linear, c, in.r_star, in.m_star) : 0.0;
    const auto out = contact_force(s_.law, s_.linear, c, in, xi, s_.dt);
    f[0] += out.force.x, f[1] += out.force.y, f[2] += out.force.z;
    t[0] += out.torque_a.x, t[1] += out.torque_a.y, t[2] += out.torque_a.z;
  }
}

dem_detail::ContactSources DemSystem::contact_sources() {
  const Particles& p = p_;
  return {p.vx.data(), p.vy.data(), p.vz.data(), p.wx.data(), p.wy.data(), p.wz.data(), p.radius.data(),
          p.inv_mass.data(), p.inv_inertia.data(), p.material.data(), coefficients_.data(),
          static_cast<std::int32_t>(nm_ + 1), xi_.data()};
}

void DemSystem::init_forces(std::size_t b, std::size_t e) {
  // The start of each owned particle's sums (then its row, then the shares), so that the entry
  // pass only adds: zero (which the first half kick already left, once it has read the forces),
  // then the walls of the few particles near one. Gravity is the kick's.
  double* __restrict fx = p_.fx.data();
  double* __restrict fy = p_.fy.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tx = p_.tx.data();
  double* __restrict ty = p_.ty.data();
  double* __restrict tz = p_.tz.data();
  if (!forces_clear_) {
#pragma omp simd
    for (std::size_t i = b; i < e; ++i) fx[i] = fy[i] = fz[i] = tx[i] = ty[i] = tz[i] = 0.0;
  }
  if (s_.law == ContactLaw::kHertzMindlin)
    batched_wall_contacts<ContactLaw::kHertzMindlin>(b, e);
  else
    batched_wall_contacts<ContactLaw::kLinear>(b, e);
}

template <ContactLaw kLaw>
void DemSystem::batched_wall_contacts(std::size_t b, std::size_t e) {
  // The wall candidates of the particles near a wall in [b, e): the overlap test here, the
  // touching ones in batches for the SIMD law (contact_batch.hpp); each particle's walls are
  // added in candidate order, as wall_contacts adds them.
  using dem_detail::kContactBatch;
  const Particles& p = p_;
  const dem_detail::ContactSources src = contact_sources();
  double* __restrict fx = p_.fx.data();
  double* __restrict fy = p_.fy.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tx = p_.tx.data();
  double* __restrict ty = p_.ty.data();
  double* __restrict tz = p_.tz.data();
  dem_detail::WallBatch batch;
  auto flush = [&] {
    if (any_rolling_)
      dem_detail::wall_batch<kLaw, true>(batch, src, wall_xi_.data(), s_.linear, s_.dt);
    else
      dem_detail::wall_batch<kLaw, false>(batch, src, wall_xi_.data(), s_.linear, s_.dt);
    for (int l = 0; l < batch.count; ++l) {
      const std::size_t i = batch.i[l];
      fx[i] += batch.force[0][l], fy[i] += batch.force[1][l], fz[i] += batch.force[2][l];
      tx[i] += batch.torque[0][l], ty[i] += batch.torque[1][l], tz[i] += batch.torque[2][l];
    }
    batch.count = 0;
  };
  const auto first = std::lower_bound(near_wall_.begin(), near_wall_.end(), b);
  const auto last = std::lower_bound(first, near_wall_.end(), e);
  for (auto it = first; it != last; ++it) {
    const std::size_t i = *it;
    const double ri = p.radius[i];
    for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k) {
      const Wall& wall = s_.walls[wall_[k]];
      const double rel[3] = {p.x[i] - wall.point[0], p.y[i] - wall.point[1], p.z[i] - wall.point[2]};
      const double overlap = ri - dot(rel, wall.normal.data());
      if (!(overlap > 0.0)) {
        double* xi = &wall_xi_[3 * std::size_t{k}];
        xi[0] = xi[1] = xi[2] = 0.0;
        continue;
      }
      if (batch.count == kContactBatch) flush();
      const int l = batch.count++;
      const std::size_t pair = coefficient_index(p.material[i], wall.material >= 0 ? wall.material : static_cast<int>(nm_));
      batch.i[l] = static_cast<std::uint32_t>(i), batch.candidate[l] = k, batch.overlap[l] = overlap;
      batch.coefficients[l] = static_cast<std::uint32_t>(pair);
      for (int a = 0; a < 3; ++a) batch.normal[a][l] = wall.normal[a];
      if constexpr (kLaw == ContactLaw::kLinear)  // r* and m* as wall_contacts has them
        batch.linear_kn[l] = linear_normal_stiffness(s_.linear, coefficients_[pair], ri, 1.0 / p.inv_mass[i]);
    }
  }
  flush();
}

template <bool kOwnedRows>
std::size_t DemSystem::scan_entries(std::size_t b, std::size_t e, std::size_t& pos, std::size_t& end) {
  // The law and the periodic wrap as template arguments: the hot loop tests neither.
  constexpr ContactLaw kHertz = ContactLaw::kHertzMindlin, kLinear = ContactLaw::kLinear;
  if (s_.law == kHertz)
    return any_periodic_ ? scan_entries<kOwnedRows, kHertz, true>(b, e, pos, end) : scan_entries<kOwnedRows, kHertz, false>(b, e, pos, end);
  return any_periodic_ ? scan_entries<kOwnedRows, kLinear, true>(b, e, pos, end) : scan_entries<kOwnedRows, kLinear, false>(b, e, pos, end);
}

template <bool kOwnedRows, ContactLaw kLaw, bool kWrap>
std::size_t DemSystem::scan_entries(std::size_t b, std::size_t e, std::size_t& pos, std::size_t& end) {
  // The hot loop of a DEM step, over list entries rather than rows: no row-length branch, and
  // most entries, which do not touch, cost only the distance test. Touching entries wait in a
  // batch for the SIMD contact kernel (contact_batch.hpp), then add to their owners' sums in
  // memory in entry order (that is in the row's order) and leave their shares. The spring is
  // only written when a contact has just opened (the kSpringSet bit, not three float compares).
  using dem_detail::ContactBatch;
  using dem_detail::kContactBatch;
  const Particles& p = p_;
  const double* __restrict px = p.x.data();
  const double* __restrict py = p.y.data();
  const double* __restrict pz = p.z.data();
  const double* __restrict pr = p.radius.data();
  std::uint32_t* __restrict list = nbr_.data();
  const std::uint32_t* __restrict owner = owner_.data();
  double* __restrict springs = xi_.data();
  const std::size_t capacity = shares_.size() / 6, n_own = n_own_;
  const double L[3] = {period_[0], period_[1], period_[2]};
  const double iL[3] = {inv_period_[0], inv_period_[1], inv_period_[2]};
  ContactBatch batch;
  for (std::size_t k = b; k < e; ++k) {
    const std::uint32_t entry_k = list[k];
    const std::uint32_t j = partner_of(entry_k), i = owner[k];
    double dx = px[j] - px[i], dy = py[j] - py[i], dz = pz[j] - pz[i];
    if constexpr (kWrap) {
      dx -= L[0] * std::nearbyint(dx * iL[0]);
      dy -= L[1] * std::nearbyint(dy * iL[1]);
      dz -= L[2] * std::nearbyint(dz * iL[2]);
    }
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double reach = pr[i] + pr[j];
    if (d2 < reach * reach) [[unlikely]] {
      const bool shared = j < n_own;  // a ghost's share would go unused
      if (shared && pos == end) {
        // The next block of the store, unless it is full: then the caller grows it and resumes here.
        std::atomic_ref<std::size_t> next(share_next_);
        std::size_t start = next.load(std::memory_order_relaxed);
        do {
          if (start + kShareBlock > capacity) {
            contact_batch<kOwnedRows, kLaw>(batch);
            return k;
          }
        } while (!next.compare_exchange_weak(start, start + kShareBlock, std::memory_order_relaxed));
        pos = start, end = start + kShareBlock;
      }
      const int l = batch.count++;
      batch.entry[l] = static_cast<std::uint32_t>(k), batch.i[l] = i, batch.j[l] = j;
      batch.share[l] = shared ? static_cast<std::uint32_t>(pos++) : kNoShare;
      batch.d[0][l] = dx, batch.d[1][l] = dy, batch.d[2][l] = dz, batch.d2[l] = d2;
      if (!(entry_k & kSpringSet)) list[k] = entry_k | kSpringSet;
      if (batch.count == kContactBatch) contact_batch<kOwnedRows, kLaw>(batch);
    } else if (entry_k & kSpringSet) [[unlikely]] {
      double* xi = springs + 3 * k;
      xi[0] = xi[1] = xi[2] = 0.0;  // the contact opened: its spring is released
      list[k] = j;
    }
  }
  contact_batch<kOwnedRows, kLaw>(batch);
  return e;
}

template <bool kOwnedRows, ContactLaw kLaw>
void DemSystem::contact_batch(dem_detail::ContactBatch& b) {
  // The law on every lane, then in lane (= entry) order: the owner's sums, the partner's share.
  const int count = b.count;
  if (count == 0) return;
  const Particles& p = p_;
  const dem_detail::ContactSources src = contact_sources();
  if constexpr (kLaw == ContactLaw::kLinear)
    for (int l = 0; l < count; ++l) {
      const std::size_t i = b.i[l], j = b.j[l];  // r* and m* as particle_contact computes them
      const double ri = p.radius[i], rj = p.radius[j];
      b.linear_kn[l] = linear_normal_stiffness(s_.linear, coefficients(p.material[i], p.material[j]), ri * rj / (ri + rj),
                                               1.0 / (p.inv_mass[i] + p.inv_mass[j]));
    }
  // Without rolling friction anywhere the kernel leaves out its square root and divisions.
  if (any_rolling_)
    dem_detail::contact_batch<kLaw, true>(b, src, s_.linear, s_.dt);
  else
    dem_detail::contact_batch<kLaw, false>(b, src, s_.linear, s_.dt);
  double* __restrict shares = shares_.data();
  std::uint8_t* has_share = has_share_.data();
  std::uint32_t* __restrict share_at = share_at_.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fy = p_.fy.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tx = p_.tx.data();
  double* __restrict ty = p_.ty.data();
  double* __restrict tz = p_.tz.data();
  for (int l = 0; l < count; ++l) {
    const std::size_t k = b.entry[l], i = b.i[l];
    if constexpr (kOwnedRows) {
      fx[i] += b.force[0][l], fy[i] += b.force[1][l], fz[i] += b.force[2][l];
      tx[i] += b.torque[0][l], ty[i] += b.torque[1][l], tz[i] += b.torque[2][l];
    }
    if (b.share[l] != kNoShare) {
      share_at[k] = b.share[l];
      double* s = shares + 6 * std::size_t{b.share[l]};
      for (int a = 0; a < 3; ++a) s[a] = -b.force[a][l], s[3 + a] = b.torque_b[a][l];
      std::atomic_ref<std::uint8_t>(has_share[b.j[l]]).store(1, std::memory_order_relaxed);  // other rows may mark j too
    }
  }
  b.count = 0;
}

void DemSystem::add_shares(std::size_t b, std::size_t e) {
  // After every row: the shares of the pairs this particle is the partner of, by owner id
  // (kSpringSet now says exactly which entries touch).
  const std::uint32_t* __restrict rev_begin = rev_begin_.data();
  const std::uint32_t* __restrict rev = rev_.data();
  const std::uint32_t* __restrict list = nbr_.data();
  const std::uint32_t* __restrict share_at = share_at_.data();
  const double* __restrict shares = shares_.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fy = p_.fy.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tx = p_.tx.data();
  double* __restrict ty = p_.ty.data();
  double* __restrict tz = p_.tz.data();
  std::uint8_t* __restrict has_share = has_share_.data();
  for (std::size_t i = b; i < e; ++i) {
    if (!has_share[i]) continue;  // most particles: no touching partner of lower id
    has_share[i] = 0;
    double f[3] = {fx[i], fy[i], fz[i]}, t[3] = {tx[i], ty[i], tz[i]};
    for (std::uint32_t q = rev_begin[i]; q < rev_begin[i + 1]; ++q) {
      const std::uint32_t k = rev[q];
      if (!(list[k] & kSpringSet)) continue;
      const double* s = shares + 6 * std::size_t{share_at[k]};
      for (int a = 0; a < 3; ++a) f[a] += s[a], t[a] += s[3 + a];
    }
    fx[i] = f[0], fy[i] = f[1], fz[i] = f[2];
    tx[i] = t[0], ty[i] = t[1], tz[i] = t[2];
  }
}

void DemSystem::compute_forces() {
  const std::size_t n_own = n_own_, n = p_.size();  // rows: the owned, then the ghosts (with a halo)
  if (s_.strategy == ForceStrategy::kPairs) {
    pair_strategy_forces();
    return;
  }
  // Contacts are where the pile is dense, so equal chunks of slots are unequal work (1.8 : 1
  // seen on the benchmark's settling box): the chunks follow the measured times. Each particle's
  // sums are in an order fixed by ids, so the partition cannot change a result.
  const int workers = workers_for(n_own);
  force_chunks_.prepare(n_own, workers);
  resume_.resize(static_cast<std::size_t>(workers));
  // Worker w's entries: those of its owned rows, then those of its share of the ghost rows.
  const std::uint32_t* row = nbr_begin_.data();
  auto own_entries = [&](int w) {
    const IndexRange r = force_chunks_.chunk(w);
    return IndexRange{row[r.begin], row[r.end]};
  };
  auto ghost_entries = [&](int w) {
    const IndexRange r = chunk_of(n - n_own, workers, w);
    return IndexRange{row[n_own + r.begin], row[n_own + r.end]};
  };
  for (int w = 0; w < workers; ++w) resume_[static_cast<std::size_t>(w)] = {own_entries(w).begin, ghost_entries(w).begin, 0, 0};
  // A pile that settles after an impact may not rebuild for a long time: the store is also
  // looked at every kStoreCheck steps (here, where no share is pending).
  if (++steps_since_store_check_ >= kStoreCheck) give_back_shares();
  if (shares_.empty()) resize_with_slack(shares_, 6 * (nbr_.size() / 8 + kShareBlock * static_cast<std::size_t>(workers)));
  share_next_ = 0;
  for (bool first = true;; first = false) {
    run_workers(workers, [&](int w) {
      std::array<std::size_t, 4>& next = resume_[static_cast<std::size_t>(w)];
      const double start = omp_get_wtime();
      if (first) init_forces(force_chunks_.chunk(w).begin, force_chunks_.chunk(w).end);
      const std::size_t own_end = own_entries(w).end;
      next[0] = scan_entries<true>(next[0], own_end, next[2], next[3]);
      if (next[0] == own_end) next[1] = scan_entries<false>(next[1], ghost_entries(w).end, next[2], next[3]);
      force_chunks_.record(w, omp_get_wtime() - start);
    });
    std::size_t processed = 0;
    for (int w = 0; w < workers; ++w) {
      const auto& next = resume_[static_cast<std::size_t>(w)];
      processed += (next[0] - own_entries(w).begin) + (next[1] - ghost_entries(w).begin);
    }
    if (processed == nbr_.size()) break;
    // The store was full: grow it (keeping the shares written) by an eighth and finish the
    // entries left. Its capacity is memory a dense pile keeps: rebuild() gives back what a
    // passing peak left (docs/dem.md).
    const std::size_t need = share_next_ + share_next_ / 8 + kShareBlock * static_cast<std::size_t>(workers);
    shares_.reserve(6 * need);
    shares_.resize(6 * need);
  }
  share_peak_ = std::max(share_peak_, share_next_);
  forces_clear_ = false;
  shares_pending_ = true;  // added by the next second half kick (kick_pass), or finish_forces()
  force_chunks_.rebalance();
}

void DemSystem::pair_strategy_forces() {
  // Each pair once: both sides' force and torque into the entry (the partner's exactly what its
  // own evaluation would give), then per particle the same sums as the spatial strategy, in
  // the same order. Without a halo (refused for this strategy): every slot is owned.
  const std::size_t n = n_own_;
  const Particles& p = p_;
  const ContactArrays arrays(p);
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* z = p.z.data();
  const std::uint32_t* nbr = nbr_.data();
  double* entry = entry_force_.data();
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i)
      for (std::uint32_t k = nbr_begin_[i]; k < nbr_begin_[i + 1]; ++k) {
        const std::uint32_t j = partner_of(nbr[k]);
        double d[3] = {x[j] - x[i], y[j] - y[i], z[j] - z[i]};
        min_image(d);
        const double d2 = dot(d, d);
        const double reach = arrays.radius[i] + arrays.radius[j];
        double* r = entry + 12 * std::size_t{k};
        double* xi = &xi_[3 * std::size_t{k}];
        if (d2 < reach * reach) {
          const auto out = particle_contact(arrays, i, j, d, d2, coefficients(p.material[i], p.material[j]), s_.law,
                                            s_.linear, xi, s_.dt);
          const double f[3] = {out.force.x, out.force.y, out.force.z};
          const double ta[3] = {out.torque_a.x, out.torque_a.y, out.torque_a.z};
          const double tb[3] = {out.torque_b.x, out.torque_b.y, out.torque_b.z};
          for (int a = 0; a < 3; ++a) r[a] = f[a], r[3 + a] = ta[a], r[6 + a] = -f[a], r[9 + a] = tb[a];
        } else {
          for (int a = 0; a < 12; ++a) r[a] = 0.0;
          xi[0] = xi[1] = xi[2] = 0.0;
        }
      }
  });
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      double f[3] = {0.0, 0.0, 0.0};  // gravity: added by the kick
      double t[3] = {0, 0, 0};
      wall_contacts(i, f, t);
      for (std::uint32_t k = nbr_begin_[i]; k < nbr_begin_[i + 1]; ++k) {
        const double* r = entry + 12 * std::size_t{k};
        for (int a = 0; a < 3; ++a) f[a] += r[a], t[a] += r[3 + a];
      }
      for (std::uint32_t q = rev_begin_[i]; q < rev_begin_[i + 1]; ++q) {
        const double* r = entry + 12 * std::size_t{rev_[q]} + 6;
        for (int a = 0; a < 3; ++a) f[a] += r[a], t[a] += r[3 + a];
      }
      p_.fx[i] = f[0], p_.fy[i] = f[1], p_.fz[i] = f[2];
      p_.tx[i] = t[0], p_.ty[i] = t[1], p_.tz[i] = t[2];
    }
  });
}

void DemSystem::prepare_pair_strategy() {
  if (s_.strategy != ForceStrategy::kPairs) return;
  resize_with_slack(entry_force_, 12 * nbr_.size());
}

void DemSystem::step() { advance(1); }

void DemSystem::start_step() {
  kick_and_drift(false);
  compute_forces();
}

void DemSystem::finish_step() {
  const std::size_t bad = kick_pass<true, false>();
  throw_if_blown_up(bad);
}

void DemSystem::advance(std::uint64_t steps) {
  for (std::uint64_t s = 0; s < steps; ++s) {
    kick_and_drift(s > 0);
    compute_forces();
  }
  if (steps > 0) {
    // The last step's second half kick, alone; its blow-up check reports this step.
    const std::size_t bad = kick_pass<true, false>();
    throw_if_blown_up(bad);
  }
}

template <bool kSecondHalf, bool kFirstHalf, bool kWrap>
void DemSystem::kick_range(std::size_t b, std::size_t e, double& max_move2, std::size_t& blown, std::size_t& outside) {
  // One restrict pointer per array and no branch in the loop, so that it vectorises: it
  // streams the whole state once per step.
  const std::size_t n = n_own_;
  const double dt = s_.dt, half = 0.5 * dt;
  Particles& p = p_;
  double* __restrict x = p.x.data();
  double* __restrict y = p.y.data();
  double* __restrict z = p.z.data();
  double* __restrict vx = p.vx.data();
  double* __restrict vy = p.vy.data();
  double* __restrict vz = p.vz.data();
  double* __restrict wx = p.wx.data();
  double* __restrict wy = p.wy.data();
  double* __restrict wz = p.wz.data();
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  double* __restrict tx = p.tx.data();
  double* __restrict ty = p.ty.data();
  double* __restrict tz = p.tz.data();
  const double* __restrict inv_mass = p.inv_mass.data();
  const double* __restrict inv_inertia = p.inv_inertia.data();
  const float* __restrict x0 = x0_.data();
  const float* __restrict y0 = y0_.data();
  const float* __restrict z0 = z0_.data();
  const Box& box = s_.domain;
  const bool wrap[3] = {s_.periodic[0], s_.periodic[1], s_.periodic[2]};
  double lo[3], hi[3], length[3], inv_length[3], start[3];
  for (int a = 0; a < 3; ++a) {
    // Periodic axes never fail the range test; their coordinates wrap instead.
    lo[a] = wrap[a] ? -std::numeric_limits<double>::max() : box.min[a];
    hi[a] = wrap[a] ? std::numeric_limits<double>::max() : box.max[a];
    length[a] = period_[a], inv_length[a] = inv_period_[a], start[a] = box.min[a];
  }
  const double gh[3] = {s_.gravity[0] * half, s_.gravity[1] * half, s_.gravity[2] * half};
  const double limit2 = s_.max_speed * s_.max_speed;
  constexpr double kLargest = std::numeric_limits<double>::max();
  // The periodic wrap of one axis, and the move since the last rebuild (minimum image).
  auto drift = [&](int a, double& c, double c0) {
    double d = c - c0;
    if constexpr (kWrap) {
      const double wrapped = c - length[a] * std::floor((c - start[a]) * inv_length[a]);
      double dw = wrapped - c0;
      dw -= length[a] * std::nearbyint(dw * inv_length[a]);
      c = wrap[a] ? wrapped : c;
      d = wrap[a] ? dw : d;
    }
    return d;
  };
  // The second half kick of the previous step (and the first slot that blew up: NaN, or
  // faster than max_speed; it keeps that velocity, which the error reports), then the first
  // half kick and drift of this step (the largest squared move since the last rebuild, the
  // first slot that left the domain or is not finite): in one pass they cost one read of the
  // state, with the same arithmetic as apart.
#pragma omp simd reduction(max : max_move2) reduction(min : blown, outside)
  for (std::size_t i = b; i < e; ++i) {
    const double im = inv_mass[i] * half, ii = inv_inertia[i] * half;
    double ux = vx[i], uy = vy[i], uz = vz[i], sx = wx[i], sy = wy[i], sz = wz[i];
    bool stop = false;
    if constexpr (kSecondHalf) {
      ux += fx[i] * im + gh[0], uy += fy[i] * im + gh[1], uz += fz[i] * im + gh[2];
      sx += tx[i] * ii, sy += ty[i] * ii, sz += tz[i] * ii;
      const double v2 = ux * ux + uy * uy + uz * uz, w2 = sx * sx + sy * sy + sz * sz;
      stop = !(v2 <= limit2) || !(w2 <= kLargest);
      blown = std::min(blown, stop ? i : n);
    }
    if constexpr (kFirstHalf) {
      const double kx = ux + fx[i] * im + gh[0], ky = uy + fy[i] * im + gh[1], kz = uz + fz[i] * im + gh[2];
      const double qx = sx + tx[i] * ii, qy = sy + ty[i] * ii, qz = sz + tz[i] * ii;
      ux = stop ? ux : kx, uy = stop ? uy : ky, uz = stop ? uz : kz;
      sx = stop ? sx : qx, sy = stop ? sy : qy, sz = stop ? sz : qz;
      double cx = x[i] + kx * dt, cy = y[i] + ky * dt, cz = z[i] + kz * dt;
      const double dx = drift(0, cx, double(x0[i])), dy = drift(1, cy, double(y0[i])), dz = drift(2, cz, double(z0[i]));
      // The range test also catches NaN.
      const bool out = !(cx >= lo[0] && cx <= hi[0]) || !(cy >= lo[1] && cy <= hi[1]) || !(cz >= lo[2] && cz <= hi[2]);
      outside = std::min(outside, out && !stop ? i : n);
      max_move2 = std::max(max_move2, dx * dx + dy * dy + dz * dz);
      x[i] = stop ? x[i] : cx, y[i] = stop ? y[i] : cy, z[i] = stop ? z[i] : cz;
    }
    vx[i] = ux, vy[i] = uy, vz[i] = uz, wx[i] = sx, wy[i] = sy, wz[i] = sz;
    if constexpr (kFirstHalf) fx[i] = fy[i] = fz[i] = tx[i] = ty[i] = tz[i] = 0.0;
  }
}

template <bool kSecondHalf, bool kFirstHalf>
std::size_t DemSystem::kick_pass(double* max_move2_out, std::size_t* outside_out) {
  // After a rebuild: other slots, perhaps other particles (migration), perhaps moved arrays;
  // kick_range reads everything afresh.
  const std::size_t n = n_own_;
  double max_move2 = 0.0;
  std::size_t blown = n, outside = n;
  const int workers = workers_for(n);
  // The spatial strategy's shares are added here, tile by tile, just before the kick reads the
  // forces: the forces then cross memory once per step, not three times.
  const bool add = kSecondHalf && shares_pending_;
  constexpr std::size_t kTile = 256;  // particles: their forces and torques stay in L1 between the two loops
  // The shares sit where the pile is dense: with them the chunks follow the measured times.
  kick_chunks_.prepare(n, workers);
#pragma omp parallel for reduction(max : max_move2) reduction(min : blown, outside) num_threads(workers) schedule(static)
  for (int w = 0; w < workers; ++w) {
    const IndexRange r = kick_chunks_.chunk(w);
    const double start = omp_get_wtime();
    for (std::size_t b = r.begin; b < r.end; b += kTile) {
      const std::size_t e = std::min(r.end, b + kTile);
      if (add) add_shares(b, e);
      if (any_periodic_)
        kick_range<kSecondHalf, kFirstHalf, true>(b, e, max_move2, blown, outside);
      else
        kick_range<kSecondHalf, kFirstHalf, false>(b, e, max_move2, blown, outside);
    }
    kick_chunks_.record(w, omp_get_wtime() - start);
  }
  kick_chunks_.rebalance();
  if (kSecondHalf) shares_pending_ = false;
  if (kFirstHalf) forces_clear_ = true;
  if (max_move2_out) *max_move2_out = max_move2;
  if (outside_out) *outside_out = outside;
  return blown;
}

void DemSystem::kick_and_drift(bool finish_previous) {
  double max_move2 = 0.0;
  std::size_t bad = n_own_;
  if (finish_previous) {
    const std::size_t blown = kick_pass<true, true>(&max_move2, &bad);
    throw_if_blown_up(blown);  // the previous step's, before this one counts
  } else {
    kick_pass<false, true>(&max_move2, &bad);
  }
  ++step_;
  time_ += s_.dt;
  const Particles& p = p_;
  if (const std::uint64_t who = first_bad(bad); who != kNone) {
    if (bad >= n_own_ || p.id[bad] != who)
      throw Error("step " + std::to_string(step_) + ": particle " + std::to_string(who) +
                  " left the domain (reported by the process that owns it)");
    const bool finite = std::isfinite(p.x[bad]) && std::isfinite(p.y[bad]) && std::isfinite(p.z[bad]);
    throw Error("step " + std::to_string(step_) + ": particle " + std::to_string(p.id[bad]) +
                (finite ? " left the domain at " : " has a non-finite position ") + vec_text(p.x[bad], p.y[bad], p.z[bad]));
  }
  if (halo_) max_move2 = halo_->max(max_move2);  // every process rebuilds at the same steps
  if (s_.rebuild_every_step || !(max_move2 <= move_limit2_)) {
    keep_history();
    rebuild(true);
  } else if (halo_) {
    halo_->refresh(p_);
  }
}

void DemSystem::throw_if_blown_up(std::size_t bad) const {
  const Particles& p = p_;
  if (const std::uint64_t who = first_bad(bad); who != kNone) {
    if (bad >= n_own_ || p.id[bad] != who)
      throw Error("step " + std::to_string(step_) + ": particle " + std::to_string(who) +
                  " blew up (reported by the process that owns it); reduce dt or check the overlaps");
    throw Error("step " + std::to_string(step_) + ": particle " + std::to_string(p.id[bad]) +
                " blew up: velocity " + vec_text(p.vx[bad], p.vy[bad], p.vz[bad]) + " (limit " +
                std::to_string(s_.max_speed) + " m/s); reduce dt or check the overlaps");
  }
}

std::uint64_t DemSystem::first_bad(std::size_t bad) const {
  // Without a halo: the slot's id. With one: the smallest such id of any process, so that every
  // process stops at the same step with the same particle.
  const std::uint64_t mine = bad < n_own_ ? p_.id[bad] : kNone;
  return halo_ ? halo_->min(mine) : mine;
}

DemStats DemSystem::stats() const {
  DemStats st;
  const std::size_t n = n_own_;
  for (std::size_t i = 0; i < n; ++i) {
    const double m = 1.0 / p_.inv_mass[i], inertia = 1.0 / p_.inv_inertia[i];
    st.kinetic += 0.5 * m * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    st.rotational += 0.5 * inertia * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
    st.potential -= m * (s_.gravity[0] * p_.x[i] + s_.gravity[1] * p_.y[i] + s_.gravity[2] * p_.z[i]);
    const double ri = p_.radius[i];
    for (std::uint32_t k = nbr_begin_[i]; k < nbr_begin_[i + 1]; ++k) {
      const std::uint32_t j = partner_of(nbr_[k]);  // each pair once: in the lower id's row
      double d[3] = {p_.x[j] - p_.x[i], p_.y[j] - p_.y[i], p_.z[j] - p_.z[i]};
      min_image(d);
      const double overlap = ri + p_.radius[j] - std::sqrt(dot(d, d));
      if (overlap <= 0.0) continue;
      ++st.contacts;
      st.max_overlap = std::max(st.max_overlap, overlap);
      const double mj = 1.0 / p_.inv_mass[j];
      st.elastic += elastic_energy(s_.law, s_.linear, coefficients(p_.material[i], p_.material[j]),
                                   overlap, ri * p_.radius[j] / (ri + p_.radius[j]), m * mj / (m + mj));
    }
    for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k) {
      const Wall& wall = s_.walls[wall_[k]];
      const double rel[3] = {p_.x[i] - wall.point[0], p_.y[i] - wall.point[1], p_.z[i] - wall.point[2]};
      const double overlap = ri - dot(rel, wall.normal.data());
      if (overlap <= 0.0) continue;
      ++st.contacts;
      st.max_overlap = std::max(st.max_overlap, overlap);
      const int wm = wall.material >= 0 ? wall.material : static_cast<int>(nm_);
      st.elastic += elastic_energy(s_.law, s_.linear, coefficients(p_.material[i], wm), overlap, ri, m);
    }
  }
  if (halo_) {
    double sums[5] = {st.kinetic, st.rotational, st.potential, st.elastic, double(st.contacts)};
    halo_->sum(sums);
    st.kinetic = sums[0], st.rotational = sums[1], st.potential = sums[2], st.elastic = sums[3];
    st.contacts = static_cast<std::size_t>(sums[4]);
    st.max_overlap = halo_->max(st.max_overlap);
  }
  return st;
}

std::size_t DemSystem::memory_bytes() const {
  std::size_t doubles = kParticleArrays.size() * p_.x.capacity() + xi_.capacity() + wall_xi_.capacity();
  // Everything the system holds, scratch for rebuilds included.
  doubles += hist_.xi.capacity() + scratch_.capacity() + entry_force_.capacity() + shares_.capacity() +
             bx_.capacity() + by_.capacity() + bz_.capacity();
  std::size_t words = p_.id.capacity() + p_.material.capacity() + nbr_begin_.capacity() +
                      nbr_.capacity() + wall_begin_.capacity() + wall_.capacity() +
                      rev_begin_.capacity() + rev_.capacity() + owner_.capacity() + share_at_.capacity() + hist_.begin.capacity() +
                      hist_.key.capacity() + near_wall_.capacity() + from_.capacity() + slot_.capacity() + x0_.capacity() + y0_.capacity() + z0_.capacity();  // floats
  return doubles * sizeof(double) + words * 4 + has_share_.capacity() + grid_.memory_bytes();
}

DemSystem::State DemSystem::state() const { return gather_state(); }

DemSystem::State DemSystem::gather_state() const {
  // The state in id order, whatever the storage order and the process count: checkpoints and
  // frames of equal states are equal files. Every owned particle as one record of doubles (ids and counts are exact in a double):
  // 18 arrays, id, material, x0, y0, z0, partner count, (partner id, spring) per partner,
  // wall count, (wall, spring) per wall candidate.
  // Record offsets: the arrays, then id, material, x0..z0, the partner count.
  constexpr std::size_t kId = kParticleArrays.size(), kMaterial = kId + 1, kRef = kId + 2, kPartners = kId + 5;
  std::vector<double> mine;
  for (std::size_t i = 0; i < n_own_; ++i) {
    for_each_array(p_, [&](const AlignedVector<double>& a) { mine.push_back(a[i]); });
    mine.insert(mine.end(), {double(p_.id[i]), double(p_.material[i]), double(x0_[i]), double(y0_[i]), double(z0_[i]),
                             double(rev_begin_[i + 1] - rev_begin_[i] + nbr_begin_[i + 1] - nbr_begin_[i])});
    // Every partner in id order, each spring as particle i sees it: first the lower ids (the
    // owner's spring, negated), then the row.
    for (std::uint32_t q = rev_begin_[i]; q < rev_begin_[i + 1]; ++q) {
      const std::size_t k = rev_[q];
      mine.insert(mine.end(), {double(p_.id[owner_[rev_[q]]]), -xi_[3 * k], -xi_[3 * k + 1], -xi_[3 * k + 2]});
    }
    for (std::uint32_t k = nbr_begin_[i]; k < nbr_begin_[i + 1]; ++k)
      mine.insert(mine.end(), {double(p_.id[partner_of(nbr_[k])]), xi_[3 * k], xi_[3 * k + 1], xi_[3 * k + 2]});
    mine.push_back(double(wall_begin_[i + 1] - wall_begin_[i]));
    for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k)
      mine.insert(mine.end(), {double(wall_[k]), wall_xi_[3 * k], wall_xi_[3 * k + 1], wall_xi_[3 * k + 2]});
  }
  State st;
  st.step = step_, st.rebuilds = rebuilds_, st.time = time_;
  st.gravity = s_.gravity;
  std::vector<double> all;
  if (halo_) {
    const std::vector<char> bytes = halo_->gather({reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(double)});
    if (!halo_->root()) return st;
    all.resize(bytes.size() / sizeof(double));
    std::memcpy(all.data(), bytes.data(), all.size() * sizeof(double));
  } else {
    all = std::move(mine);
  }
  // The records, then the state one process would hold with the particles in id order.
  std::vector<std::size_t> at;
  for (std::size_t q = 0; q < all.size();) {
    at.push_back(q);
    q += kPartners;
    q += 1 + 4 * static_cast<std::size_t>(all[q]);
    q += 1 + 4 * static_cast<std::size_t>(all[q]);
  }
  std::sort(at.begin(), at.end(), [&](std::size_t u, std::size_t v) { return all[u + kId] < all[v + kId]; });
  const std::size_t n = at.size();
  std::vector<std::uint32_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::uint32_t>(all[at[i] + kId]);
  Particles& g = st.particles;
  for_each_array(g, [&](AlignedVector<double>& a) { a.resize(n); });
  g.id = ids;
  g.material.resize(n);
  st.nbr_begin.assign(1, 0);
  st.wall_begin.assign(1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double* r = &all[at[i]];
    int f = 0;
    for_each_array(g, [&](AlignedVector<double>& a) { a[i] = r[f++]; });
    g.material[i] = static_cast<std::int32_t>(r[kMaterial]);
    st.x0.push_back(static_cast<float>(r[kRef])), st.y0.push_back(static_cast<float>(r[kRef + 1])), st.z0.push_back(static_cast<float>(r[kRef + 2]));
    const auto partners = static_cast<std::size_t>(r[kPartners]);
    for (std::size_t k = 0; k < partners; ++k) {
      const double* e = r + kPartners + 1 + 4 * k;
      const auto j = std::lower_bound(ids.begin(), ids.end(), static_cast<std::uint32_t>(e[0]));
      st.nbr.push_back(static_cast<std::uint32_t>(j - ids.begin()));
      st.xi.insert(st.xi.end(), e + 1, e + 4);
    }
    st.nbr_begin.push_back(static_cast<std::uint32_t>(st.nbr.size()));
    const double* w = r + kPartners + 1 + 4 * partners;
    for (std::size_t k = 0; k < static_cast<std::size_t>(w[0]); ++k) {
      st.wall.push_back(static_cast<std::uint32_t>(w[1 + 4 * k]));
      st.wall_xi.insert(st.wall_xi.end(), w + 2 + 4 * k, w + 5 + 4 * k);
    }
    st.wall_begin.push_back(static_cast<std::uint32_t>(st.wall.size()));
  }
  return st;
}

void DemSystem::restore(State st) {
  const std::size_t n = st.particles.size();
  if (n != n_total_) throw Error("checkpoint: it holds " + std::to_string(n) +
                                 " particles, the scene " + std::to_string(n_total_));
  if (st.nbr_begin.size() != n + 1 || !valid_row_starts(st.nbr_begin, st.nbr.size()) ||
      st.xi.size() != 3 * st.nbr.size() || st.wall_begin.size() != n + 1 ||
      !valid_row_starts(st.wall_begin, st.wall.size()) || st.wall_xi.size() != 3 * st.wall.size() ||
      st.x0.size() != n || st.y0.size() != n || st.z0.size() != n)
    throw Error("checkpoint: inconsistent neighbour list or history sizes");
  for (std::uint32_t j : st.nbr)
    if (j >= n) throw Error("checkpoint: neighbour index out of range");
  for (std::uint32_t w : st.wall)
    if (w >= s_.walls.size()) throw Error("checkpoint: wall index out of range");
  if (!all_finite(st.xi) || !all_finite(st.wall_xi)) throw Error("checkpoint: a contact spring is not a finite number");
  if (!std::isfinite(st.time) || st.time < 0.0) throw Error("checkpoint: the time is not a finite number >= 0");
  for (auto member : {&Particles::fx, &Particles::fy, &Particles::fz, &Particles::tx, &Particles::ty, &Particles::tz})
    if (!all_finite(st.particles.*member)) throw Error("checkpoint: a force or torque is not a finite number");
  if (!all_finite(st.x0) || !all_finite(st.y0) || !all_finite(st.z0))
    throw Error("checkpoint: a reference position is not a finite number");

  // The particles this process owns, with their springs keyed by partner id; the neighbour
  // list is then rebuilt. The results do not depend on when lists are rebuilt (every touching
  // pair is in any list, the sums run in id order, springs follow ids), so the run continues
  // bit for bit on any process count.
  Particles& q = st.particles;
  p_ = Particles{};
  hist_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (halo_ && !halo_->owns(q.x[i], q.y[i], q.z[i])) continue;
    p_.append(q, i);
    for (std::uint32_t k = st.nbr_begin[i]; k < st.nbr_begin[i + 1]; ++k) {
      // hist_ holds each spring as the pair's owner (the lower id) sees it.
      const double* xi = &st.xi[3 * std::size_t{k}];
      const double owner_view[3] = {-xi[0], -xi[1], -xi[2]};
      hist_.keep(q.id[st.nbr[k]], q.id[st.nbr[k]] > q.id[i] ? xi : owner_view);
    }
    for (std::uint32_t k = st.wall_begin[i]; k < st.wall_begin[i + 1]; ++k) hist_.keep(kWallTag | st.wall[k], &st.wall_xi[3 * std::size_t{k}]);
    hist_.end_row();
  }
  n_own_ = p_.size();
  check_particles();
  shares_pending_ = false;  // the checkpoint's forces are complete
  forces_clear_ = false;
  step_ = st.step;
  time_ = st.time;
  rebuild(true);
  rebuilds_ = st.rebuilds;
  // The positions of the last rebuild from the checkpoint, found by id (the rebuild may have
  // moved particles between processes when it balanced the load): the rebuilds stay at the
  // same steps as in the run that wrote it.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> by_id(n);
  for (std::size_t i = 0; i < n; ++i) by_id[i] = {q.id[i], static_cast<std::uint32_t>(i)};
  std::sort(by_id.begin(), by_id.end());
  for (std::size_t s = 0; s < n_own_; ++s) {
    const auto it = std::lower_bound(by_id.begin(), by_id.end(), std::pair{p_.id[s], std::uint32_t{0}});
    const std::size_t i = it->second;
    x0_[s] = static_cast<float>(st.x0[i]), y0_[s] = static_cast<float>(st.y0[i]), z0_[s] = static_cast<float>(st.z0[i]);
  }
}

}  // namespace cascade
