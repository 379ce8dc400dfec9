#include "cascade/models/spring_mass.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/simd_targets.hpp"
#include "cascade/grid/cell_size.hpp"
#include "backend_steps.hpp"

#define CASCADE_SIMD_KERNELS "spring_mass_kernels.inl"
#include "cascade/core/simd_foreach_target.inl"

namespace cascade::models {

namespace {
double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
}  // namespace

SpringMassSystem::SpringMassSystem(SpringMassSettings settings, ParticleSet particles, std::vector<Bond> bonds,
                                   std::span<const Solid> solids)
    : s_(std::move(settings)), p_(std::move(particles)) {
  if (!(s_.dt > 0)) throw Error("[simulation] dt must be positive");
  if (!(s_.radius > 0)) throw Error("[model] radius must be positive");
  if (!(s_.density > 0)) throw Error("[model] density must be positive");
  if (!(s_.spring > 0)) throw Error("[model] spring must be positive");
  if (!(s_.skin >= 0)) throw Error("[model] skin must be >= 0");
  for (double v : {s_.damping, s_.shear, s_.attraction, s_.bond_stiffness, s_.bond_damping})
    if (!(v >= 0)) throw Error("[model] damping, shear, attraction, bond_stiffness and bond_damping must be >= 0");
  if (p_.size() == 0) throw Error("no particles: add [[fluid]] or [[soft_bodies]] blocks");
  const std::size_t n = p_.size();
  for (int a = 0; a < 3; ++a)
    if (s_.domain.periodic[a] && s_.domain.box.max[a] - s_.domain.box.min[a] < 2.0 * (2.0 * s_.radius + std::max(s_.skin, 0.4 * s_.radius)))
      throw Error("[domain] a periodic axis must be at least twice (2 r + skin) long");
  // Ids are 0 .. n-1 (the bonds name them).
  slot_of_id_.assign(n, ~std::uint32_t{0});
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.id[i] >= n || slot_of_id_[p_.id[i]] != ~std::uint32_t{0})
      throw Error("particle ids must be 0 .. n-1, each once (particle " + std::to_string(p_.id[i]) + ")");
    slot_of_id_[p_.id[i]] = static_cast<std::uint32_t>(i);
  }
  for (Wall& w : s_.walls) {
    const double len = std::sqrt(dot3(w.normal.data(), w.normal.data()));
    if (!(len > 0)) throw Error(w.label + ": the normal must not be zero");
    for (double& c : w.normal) c /= len;
  }
  neighbors_.configure(cell_size::spring_mass(s_.radius), s_.skin > 0 ? s_.skin : 0.4 * s_.radius, s_.domain);
  mass_ = s_.density * 4.0 / 3.0 * std::numbers::pi * s_.radius * s_.radius * s_.radius;
  // Two springs in series per particle pair: m* = m/2, so sqrt(m*/k) = sqrt(m/(2k)); the wall
  // acts on the whole mass.
  const double k = std::max(s_.spring, s_.bond_stiffness);
  critical_ = std::sqrt(0.5 * mass_ / k);
  if (s_.dt > 0.3 * critical_ && !s_.allow_large_dt)
    throw Error("dt = " + std::to_string(s_.dt) + " s exceeds 0.3 of the critical time step sqrt(m/(2k)) = " +
                std::to_string(critical_) + " s (dt <= " + std::to_string(0.3 * critical_) +
                " s), or set force_dt = true");
  // Bonds, by id, both directions.
  if (!bonds.empty() && !(s_.bond_stiffness > 0)) throw Error("[model] soft bodies need bond_stiffness > 0");
  std::vector<std::uint32_t> count(n + 1, 0);
  for (const Bond& b : bonds) {
    if (b.a >= n || b.b >= n || b.a == b.b || !(b.rest > 0))
      throw Error("invalid bond between particles " + std::to_string(b.a) + " and " + std::to_string(b.b));
    ++count[b.a + 1], ++count[b.b + 1];
  }
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  bond_begin_ = count;
  bond_partner_.resize(2 * bonds.size());
  bond_rest_.resize(2 * bonds.size());
  for (const Bond& b : bonds) {
    bond_partner_[count[b.a]] = b.b, bond_rest_[count[b.a]++] = b.rest;
    bond_partner_[count[b.b]] = b.a, bond_rest_[count[b.b]++] = b.rest;
  }
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double x[3] = {p_.x[i], p_.y[i], p_.z[i]};
    for (int a = 0; a < 3; ++a)
      if (!(x[a] >= s_.domain.box.min[a] && x[a] <= s_.domain.box.max[a]))
        throw Error("particle " + std::to_string(p_.id[i]) + " lies outside the domain");
  }
  set_solids(solids);
  evaluate();
}

void SpringMassSystem::separation(std::size_t i, std::size_t j, double* d) const {
  d[0] = p_.x[j] - p_.x[i], d[1] = p_.y[j] - p_.y[i], d[2] = p_.z[j] - p_.z[i];
  const double* period = neighbors_.period();
  for (int a = 0; a < 3; ++a)
    if (period[a] > 0) d[a] -= period[a] * std::nearbyint(d[a] / period[a]);
}

void SpringMassSystem::evaluate() {
  if (neighbors_.update(p_)) update_slots(), build_lane_list();
  // Owner computes, in slot order: gravity, walls, soft-body bonds (spring_mass_own), then
  // (contacts<T>) the contacts of the list (collideSpheres) vectorised over the partners — every
  // pair from both sides, so the sums do not depend on the thread count.
  const SpringMassView v = view();
  parallel_for(p_.size(), [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) spring_mass_own(i, v);
  }, 1024);
  simd::with_active_target([&](auto target) { contacts<decltype(target)::value>(); });
  if (!solids_.empty()) collide_solids();
}

void SpringMassSystem::build_lane_list() {
  // Groups of kGroup consecutive slots; the group's lists side by side, as long as the
  // longest, the shorter ones padded with the particle itself.
  constexpr std::size_t L = kGroup;
  const std::size_t n = p_.size(), groups = (n + L - 1) / L;
  const VerletList& list = neighbors_.list();
  group_begin_.resize(groups + 1);
  group_begin_[0] = 0;
  for (std::size_t g = 0; g < groups; ++g) {
    std::uint32_t longest = 0;
    for (std::size_t l = 0; l < L && g * L + l < n; ++l)
      longest = std::max<std::uint32_t>(longest, static_cast<std::uint32_t>(list.neighbors(g * L + l).size()));
    group_begin_[g + 1] = group_begin_[g] + longest;
  }
  resize_with_slack(lane_index_, std::size_t(group_begin_[groups]) * L);
  resize_with_slack(lane_self_, groups * L);
  parallel_for(groups, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t g = b; g < e; ++g)
      for (std::size_t l = 0; l < L; ++l) {
        const std::size_t i = std::min(g * L + l, n - 1);  // the last group's empty lanes repeat the last particle
        lane_self_[g * L + l] = static_cast<std::uint32_t>(i);
        const auto partners = list.neighbors(i);
        for (std::uint32_t q = group_begin_[g]; q < group_begin_[g + 1]; ++q) {
          const std::size_t k = q - group_begin_[g];
          lane_index_[std::size_t(q) * L + l] = k < partners.size() && g * L + l < n ? partners[k] : static_cast<std::uint32_t>(i);
        }
      }
  }, 256);
}

SpringMassView SpringMassSystem::view() {
  plane_walls_.resize(s_.walls.size());
  for (std::size_t w = 0; w < s_.walls.size(); ++w)
    for (int a = 0; a < 3; ++a)
      plane_walls_[w].point[a] = s_.walls[w].point[a], plane_walls_[w].normal[a] = s_.walls[w].normal[a],
      plane_walls_[w].column = 0;
  const VerletList& list = neighbors_.list();
  const double* period = neighbors_.period();
  SpringMassView v;
  v.n = static_cast<std::uint32_t>(p_.size());
  v.entries = static_cast<std::uint32_t>(list.entries());
  v.p = particle_arrays(p_);
  v.id = p_.id.data();
  v.row_begin = list.begin(), v.partner = list.index();
  v.x0 = list.reference(0).data(), v.y0 = list.reference(1).data(), v.z0 = list.reference(2).data();
  v.walls = plane_walls_.data(), v.wall_count = static_cast<std::uint32_t>(plane_walls_.size());
  v.slot_of_id = slot_of_id_.data(), v.bond_begin = bond_begin_.data(), v.bond_partner = bond_partner_.data();
  v.bond_rest = bond_rest_.data();
  v.law = {s_.spring, s_.damping, s_.shear, s_.attraction, 2.0 * s_.radius};
  v.inv_mass = 1.0 / mass_, v.radius = s_.radius, v.bond_stiffness = s_.bond_stiffness, v.bond_damping = s_.bond_damping;
  v.periodic = false;
  for (int a = 0; a < 3; ++a) {
    v.gravity[a] = s_.gravity[a];
    v.period[a] = period[a], v.inv_period[a] = period[a] > 0 ? 1.0 / period[a] : 0.0;
    v.periodic = v.periodic || period[a] > 0;
  }
  return v;
}

void SpringMassSystem::set_step_backend(std::shared_ptr<SpringMassBackend> backend) {
  if (backend && !solids_.empty()) throw Error("spring-mass particles with solids (a World) step on the CPU only");
  backend_ = std::move(backend);
}

void SpringMassSystem::advance(std::uint64_t steps) {
  if (!backend_) {
    for (std::uint64_t s = 0; s < steps; ++s) step();
    return;
  }
  if (!solids_.empty()) throw Error("spring-mass particles with solids (a World) step on the CPU only");
  SpringMassBackend& device = *backend_;
  detail::advance_on_backend(
      device, {p_, neighbors_, s_.domain, step_, time_, s_.dt, adopted_}, steps, [&] { return view(); },
      [&] { update_slots(), build_lane_list(); },
      [&] {
        neighbors_.rebuild(p_);
        update_slots(), build_lane_list();
      },
      [&] { device.forces(); });
}

void SpringMassSystem::step() {
  kick_drift(p_, s_.dt, s_.domain, step_ + 1);
  ++step_;
  time_ += s_.dt;
  evaluate();
}

SpringMassSystem::State SpringMassSystem::state() const { return neighbors_.state(p_, step_, time_); }

void SpringMassSystem::restore(State st) {
  neighbors_.restore(st, p_, step_, time_);
  update_slots();
  build_lane_list();
  evaluate();
}

void SpringMassSystem::update_slots() {
  const std::uint32_t* id = p_.id.data();
  std::uint32_t* slot = slot_of_id_.data();
  parallel_for(p_.size(), [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) slot[id[i]] = static_cast<std::uint32_t>(i);
  }, 4096);
}

SpringMassStats SpringMassSystem::stats() const {
  SpringMassStats st;
  st.energy = energies(p_, mass_, s_.gravity);
  const double reach = 2.0 * s_.radius, k = s_.spring, ka = s_.attraction, r = s_.radius;
  for (std::size_t i = 0; i < p_.size(); ++i)
    for (std::uint32_t j : neighbors_.list().neighbors(i)) {
      if (j < i) continue;  // each pair once
      double d[3];
      separation(i, j, d);
      const double r2 = dot3(d, d), dist = std::sqrt(r2);
      if (dist >= reach) continue;
      ++st.contacts;
      st.max_overlap = std::max(st.max_overlap, reach - dist);
      // Hooke on the overlap, and the attraction's potential ½ k_a (d² - (2r)²), zero at touch.
      st.elastic += 0.5 * k * (reach - dist) * (reach - dist) + 0.5 * ka * (r2 - reach * reach);
    }
  for (std::size_t i = 0; i < p_.size(); ++i) {
    for (const Wall& w : s_.walls) {
      const double d = (p_.x[i] - w.point[0]) * w.normal[0] + (p_.y[i] - w.point[1]) * w.normal[1] +
                       (p_.z[i] - w.point[2]) * w.normal[2];
      if (d < r) st.elastic += 0.5 * k * (r - d) * (r - d), ++st.contacts;
    }
    for (std::uint32_t q = bond_begin_[p_.id[i]]; q < bond_begin_[p_.id[i] + 1]; ++q) {
      const std::uint32_t j = slot_of_id_[bond_partner_[q]];
      if (p_.id[j] < p_.id[i]) continue;  // each bond once
      double d[3];
      separation(i, j, d);
      const double stretch = std::sqrt(dot3(d, d)) - bond_rest_[q];
      st.elastic += 0.5 * s_.bond_stiffness * stretch * stretch;
    }
  }
  return st;
}

std::size_t SpringMassSystem::memory_bytes() const {
  return p_.memory_bytes() + neighbors_.memory_bytes() +
         (group_begin_.capacity() + lane_index_.capacity() + lane_self_.capacity()) * sizeof(std::uint32_t) +
         (bond_begin_.capacity() + bond_partner_.capacity() + slot_of_id_.capacity()) * sizeof(std::uint32_t) +
         bond_rest_.capacity() * sizeof(double);
}

}  // namespace cascade::models
