// DemEngine (the sphere DEM behind DemSystem): construction and the checks of a scene's particles and walls, statistics.
#include "dem_engine.hpp"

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
#include "dem_system_detail.hpp"

namespace cascade {

using namespace dem_detail;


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

DemEngine::DemEngine(DemSettings settings, Particles particles, Halo* halo)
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
  compute_coefficients();
  wall_active_.assign(s_.walls.size(), 1);
  check_particles();
  n_own_ = p_.size();
  if (halo_) {
    // Each process was given all particles or its share (a scene generated per process):
    // it keeps the owned ones (the rebuild fetches ghosts); what depends on all particles is
    // reduced over the processes, so either way every process sets up the same system.
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n_own_; ++i)
      if (halo_->owns(p_.x[i], p_.y[i], p_.z[i])) p_.copy_slot(i, kept++);
    n_own_ = kept;
    p_.truncate(kept);
  }
  n_total_ = all_processes(n_own_);

  max_radius_ = 0.0;
  double min_radius = std::numeric_limits<double>::infinity();
  for (double r : p_.radius) max_radius_ = std::max(max_radius_, r), min_radius = std::min(min_radius, r);
  if (halo_) max_radius_ = halo_->max(max_radius_), min_radius = -halo_->max(-min_radius);
  update_range();
  // Default skin from the smallest spheres: a skin sized for the large ones would give every
  // small sphere dozens of list entries in a polydisperse packing.
  skin_ = s_.skin > 0.0 ? s_.skin : 0.3 * (n_total_ > 0 ? min_radius : 1.0);
  if (s_.rebuild_every_step) skin_ = 1e-9 * (n_total_ > 0 ? min_radius : 1.0);  // lists of current contacts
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
    const double r = p_.radius[i], mass = 1.0 / p_.inv_mass[i];
    const PairCoefficients& floor = coefficients(p_.material[i], static_cast<int>(nm_));
    const double sink = s_.law == ContactLaw::kHertzMindlin
                            ? std::pow(3.0 * mass * g / (4.0 * floor.e_star * std::sqrt(r)), 2.0 / 3.0)
                            : mass * g / linear_normal_stiffness(s_.linear, floor, r, mass);
    if (sink / r > rest_overlap_.fraction) rest_overlap_ = {sink / r, p_.id[i]};
    dt_critical_ = std::min(dt_critical_, critical_step_of(i));
  }
  if (halo_) {
    dt_critical_ = -halo_->max(-dt_critical_);
    // The deepest sink anywhere, and of the particles that sink so deep the lowest id.
    const double deepest = halo_->max(rest_overlap_.fraction);
    const std::uint64_t who = halo_->min(rest_overlap_.fraction == deepest ? rest_overlap_.id : ~std::uint64_t{0});
    rest_overlap_ = {deepest, static_cast<std::uint32_t>(who)};
  }
  check_time_step();
  check_walls_at_start();
  // The arrays were grown particle by particle (up to 2x the size), or held every process's
  // particles: keep exactly what is used.
  for_each_array(p_, [](AlignedVector<double>& a) { a.shrink_to_fit(); });
  p_.id.shrink_to_fit();
  p_.material.shrink_to_fit();
  rebuild(false);
  compute_forces();
  finish_forces();
}

void DemEngine::give_back_shares() {
  // The share store after a peak of contacts (an impact) holds far more than the pile now
  // needs: past twice the most any step since the last look took, it is given back (the
  // factor two keeps a steady pile from giving back and taking again).
  const std::size_t blocks = kShareBlock * static_cast<std::size_t>(thread_count());
  if (shares_.capacity() / 6 > 2 * (share_peak_ + blocks)) AlignedVector<double>(6 * (share_peak_ + share_peak_ / 8 + blocks)).swap(shares_);
  share_peak_ = 0;
  steps_since_store_check_ = 0;
}

void DemEngine::finish_forces() {
  if (!shares_pending_) return;
  parallel_for(n_own_, [&](std::size_t b, std::size_t e, int) { add_shares(b, e); });
  shares_pending_ = false;
}

void DemEngine::compute_coefficients() {
  coefficients_.resize((nm_ + 1) * (nm_ + 1));
  any_extras_ = false;
  bridge_range_ = jkr_break_ = 0;
  for (std::size_t a = 0; a <= nm_; ++a)
    for (std::size_t b = 0; b <= nm_; ++b) {
      if (a == nm_ && b == nm_) continue;
      const Material& ma = s_.materials[a == nm_ ? b : a];
      const Material* mb = (a == nm_ || b == nm_) ? nullptr : &s_.materials[b];
      coefficients_[a * (nm_ + 1) + b] = pair_coefficients(s_.law, ma, mb);
      const PairCoefficients& c = coefficients_[a * (nm_ + 1) + b];
      any_extras_ = any_extras_ || c.rolling_friction > 0.0 || c.cohesion > 0.0 || c.bridge_volume > 0.0 || c.adhesion > 0.0;
      if (c.bridge_volume > 0.0) bridge_range_ = std::max(bridge_range_, c.rupture);
      if (c.adhesion > 0.0 && s_.law != ContactLaw::kHertzMindlin)
        throw Error("material " + ma.name + ": work_of_adhesion (JKR) needs contact_law = \"hertz-mindlin\"");
      // δc = −(3/4) (π² w² R* / E*²)^{1/3} (contact_model.hpp jkr_normal)
      if (c.adhesion > 0.0)
        jkr_break_ = std::max(jkr_break_, 0.75 * std::cbrt(std::numbers::pi * std::numbers::pi * c.adhesion * c.adhesion /
                                                          (c.e_star * c.e_star)));
    }
  update_range();
}

void DemEngine::update_range() {
  // R* <= the largest radius (a sphere on a wall); a little over the break so that the step
  // that breaks the neck still sees the pair.
  range_ = std::max(bridge_range_, 1.01 * jkr_break_ * std::cbrt(max_radius_));
}

double DemEngine::critical_step_of(std::size_t i) const {
  const Material& m = s_.materials[static_cast<std::size_t>(p_.material[i])];
  const double r = p_.radius[i], mass = 1.0 / p_.inv_mass[i];
  if (s_.law == ContactLaw::kHertzMindlin) return rayleigh_time_step(r, m);
  const int mi = p_.material[i];
  const double k_pp = linear_normal_stiffness(s_.linear, coefficients(mi, mi), 0.5 * r, 0.5 * mass);
  const double k_pw = linear_normal_stiffness(s_.linear, coefficients(mi, static_cast<int>(nm_)), r, mass);
  return std::min(std::sqrt(0.5 * mass / k_pp), std::sqrt(mass / k_pw));
}

void DemEngine::check_time_step() const {
  if (s_.dt > 0.3 * dt_critical_ && !s_.allow_large_dt) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "dt = %.4g s exceeds 0.3 of the critical time step %.4g s (%s): use dt <= %.4g s, "
                  "or set force_dt = true in [simulation]",
                  s_.dt, dt_critical_,
                  s_.law == ContactLaw::kHertzMindlin ? "Rayleigh" : "sqrt(m*/k)", 0.3 * dt_critical_);
    throw Error(buf);
  }
}

void DemEngine::check_particles() const {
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

void DemEngine::check_walls_at_start() const {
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


DemStats DemEngine::stats() const {
  DemStats st;
  const std::size_t n = n_own_;
  for (std::size_t i = 0; i < n; ++i) {
    const double m = 1.0 / p_.inv_mass[i], inertia = 1.0 / p_.inv_inertia[i];
    st.kinetic += 0.5 * m * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    st.rotational += 0.5 * inertia * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
    st.potential -= m * (s_.gravity[0] * p_.x[i] + s_.gravity[1] * p_.y[i] + s_.gravity[2] * p_.z[i]);
    const double ri = p_.radius[i];
    for (std::uint32_t k = list_.begin()[i]; k < list_.begin()[i + 1]; ++k) {
      const std::uint32_t j = partner_of(list_.index()[k]);  // each pair once: in the lower id's row
      double d[3] = {p_.x[j] - p_.x[i], p_.y[j] - p_.y[i], p_.z[j] - p_.z[i]};
      min_image(d);
      const double overlap = ri + p_.radius[j] - std::sqrt(dot(d, d));
      if (overlap <= 0.0) continue;
      ++st.contacts;
      st.max_overlap = std::max(st.max_overlap, overlap);
      const double mj = 1.0 / p_.inv_mass[j];
      st.elastic += contact_elastic_energy(s_.law, s_.linear, coefficients(p_.material[i], p_.material[j]),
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
      st.elastic += contact_elastic_energy(s_.law, s_.linear, coefficients(p_.material[i], wm), overlap, ri, m);
    }
  }
  st.dissipated = dissipated_;
  if (halo_) {
    double sums[6] = {st.kinetic, st.rotational, st.potential, st.elastic, double(st.contacts), st.dissipated};
    halo_->sum(sums);
    st.kinetic = sums[0], st.rotational = sums[1], st.potential = sums[2], st.elastic = sums[3];
    st.contacts = static_cast<std::size_t>(sums[4]), st.dissipated = sums[5];
    st.max_overlap = halo_->max(st.max_overlap);
  }
  return st;
}

std::size_t DemEngine::memory_bytes() const {
  std::size_t doubles = kParticleArrays.size() * p_.x.capacity() + xi_.capacity() + wall_xi_.capacity();
  // Everything the system holds, scratch for rebuilds included.
  doubles += hist_.xi.capacity() + scratch_.capacity() + entry_force_.capacity() + shares_.capacity() + step_dissipated_.capacity() +
             bx_.capacity() + by_.capacity() + bz_.capacity();
  std::size_t words = p_.id.capacity() + p_.material.capacity() + wall_begin_.capacity() + wall_.capacity() +
                      rev_begin_.capacity() + rev_.capacity() + owner_.capacity() + share_at_.capacity() + hist_.begin.capacity() +
                      hist_.key.capacity() + near_wall_.capacity() + from_.capacity() + slot_.capacity() + x0_.capacity() + y0_.capacity() + z0_.capacity();  // floats
  return doubles * sizeof(double) + words * 4 + has_share_.capacity() + grid_.memory_bytes() + list_.memory_bytes();
}

}  // namespace cascade
