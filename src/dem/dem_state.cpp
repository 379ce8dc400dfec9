// DemEngine (the sphere DEM behind DemSystem): the complete state in id order (gathered over processes) and its restore.
#include "dem_engine.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <optional>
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

DemEngine::State DemEngine::state() const { return gather_state(); }

std::size_t DemSystem::LocalState::record_length(std::span<const double> r, std::size_t at) {
  // Counts are checked against what is left before they are used: a damaged file gives 0.
  auto count_at = [&](std::size_t q) -> std::optional<std::size_t> {
    if (q >= r.size() || !(r[q] >= 0.0) || r[q] > double(r.size())) return std::nullopt;
    return static_cast<std::size_t>(r[q]);
  };
  std::size_t q = at + kPartners;
  const auto partners = count_at(q);
  if (!partners || *partners > (r.size() - q) / 4) return 0;
  q += 1 + 4 * *partners;
  const auto walls = count_at(q);
  if (!walls || *walls > (r.size() - q) / 4) return 0;
  q += 1 + 4 * *walls;
  return q <= r.size() ? q - at : 0;
}

DemEngine::LocalState DemEngine::local_state() const {
  // Every owned particle as one record of doubles (ids and counts are exact in a double), in
  // id order whatever the storage order: equal states give equal files.
  std::vector<std::uint32_t> order(n_own_);
  for (std::size_t i = 0; i < n_own_; ++i) order[i] = static_cast<std::uint32_t>(i);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return p_.id[a] < p_.id[b]; });
  LocalState st;
  st.step = step_, st.rebuilds = rebuilds_, st.time = time_, st.total = n_total_, st.count = n_own_;
  st.dissipated = dissipated_;
  std::vector<double>& mine = st.records;
  std::size_t size = 0;  // reserved whole: a growing vector would hold up to twice the state
  for (std::size_t i = 0; i < n_own_; ++i)
    size += LocalState::kPartners + 2 +
            4 * std::size_t{rev_begin_[i + 1] - rev_begin_[i] + list_.begin()[i + 1] - list_.begin()[i] +
                            wall_begin_[i + 1] - wall_begin_[i]};
  mine.reserve(size);
  for (const std::uint32_t i : order) {
    for_each_array(p_, [&](const AlignedVector<double>& a) { mine.push_back(a[i]); });
    mine.insert(mine.end(), {double(p_.id[i]), double(p_.material[i]), double(x0_[i]), double(y0_[i]), double(z0_[i]),
                             double(rev_begin_[i + 1] - rev_begin_[i] + list_.begin()[i + 1] - list_.begin()[i])});
    // Every partner in id order, each spring as particle i sees it: first the lower ids (the
    // owner's spring, negated), then the row.
    for (std::uint32_t q = rev_begin_[i]; q < rev_begin_[i + 1]; ++q) {
      const std::size_t k = rev_[q];
      mine.insert(mine.end(), {double(p_.id[owner_[rev_[q]]]), -xi_[3 * k], -xi_[3 * k + 1], -xi_[3 * k + 2]});
    }
    for (std::uint32_t k = list_.begin()[i]; k < list_.begin()[i + 1]; ++k)
      mine.insert(mine.end(), {double(p_.id[partner_of(list_.index()[k])]), xi_[3 * k], xi_[3 * k + 1], xi_[3 * k + 2]});
    mine.push_back(double(wall_begin_[i + 1] - wall_begin_[i]));
    for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k)
      mine.insert(mine.end(), {double(wall_[k]), wall_xi_[3 * k], wall_xi_[3 * k + 1], wall_xi_[3 * k + 2]});
  }
  return st;
}

DemEngine::State DemEngine::owned_particles() const {
  std::vector<std::uint32_t> order(n_own_);
  for (std::size_t i = 0; i < n_own_; ++i) order[i] = static_cast<std::uint32_t>(i);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return p_.id[a] < p_.id[b]; });
  State st;
  st.step = step_, st.rebuilds = rebuilds_, st.time = time_;
  st.gravity = s_.gravity;
  for (const std::uint32_t i : order) st.particles.append(p_, i);
  return st;
}

DemEngine::State DemEngine::gather_state() const {
  // The state in id order, whatever the storage order and the process count: checkpoints and
  // frames of equal states are equal files. The records of every process, on the first.
  using L = LocalState;
  State st;
  st.step = step_, st.rebuilds = rebuilds_, st.time = time_;
  st.gravity = s_.gravity;
  st.dissipated = dissipated_;
  if (halo_) halo_->sum({&st.dissipated, 1});
  std::vector<double> all = local_state().records;
  if (halo_) {
    const std::vector<char> bytes = halo_->gather({reinterpret_cast<const char*>(all.data()), all.size() * sizeof(double)});
    if (!halo_->root()) return st;
    all.resize(bytes.size() / sizeof(double));
    std::memcpy(all.data(), bytes.data(), all.size() * sizeof(double));
  }
  // The records, then the state one process would hold with the particles in id order.
  std::vector<std::size_t> at;
  for (std::size_t q = 0; q < all.size(); q += L::record_length(all, q)) at.push_back(q);
  std::sort(at.begin(), at.end(), [&](std::size_t u, std::size_t v) { return all[u + L::kId] < all[v + L::kId]; });
  const std::size_t n = at.size();
  std::vector<std::uint32_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::uint32_t>(all[at[i] + L::kId]);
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
    g.material[i] = static_cast<std::int32_t>(r[L::kMaterial]);
    st.x0.push_back(r[L::kReference]), st.y0.push_back(r[L::kReference + 1]), st.z0.push_back(r[L::kReference + 2]);
    const auto partners = static_cast<std::size_t>(r[L::kPartners]);
    for (std::size_t k = 0; k < partners; ++k) {
      const double* e = r + L::kPartners + 1 + 4 * k;
      const auto j = std::lower_bound(ids.begin(), ids.end(), static_cast<std::uint32_t>(e[0]));
      st.nbr.push_back(static_cast<std::uint32_t>(j - ids.begin()));
      st.xi.insert(st.xi.end(), e + 1, e + 4);
    }
    st.nbr_begin.push_back(static_cast<std::uint32_t>(st.nbr.size()));
    const double* w = r + L::kPartners + 1 + 4 * partners;
    for (std::size_t k = 0; k < static_cast<std::size_t>(w[0]); ++k) {
      st.wall.push_back(static_cast<std::uint32_t>(w[1 + 4 * k]));
      st.wall_xi.insert(st.wall_xi.end(), w + 2 + 4 * k, w + 5 + 4 * k);
    }
    st.wall_begin.push_back(static_cast<std::uint32_t>(st.wall.size()));
  }
  return st;
}

void DemEngine::restore(State st) {
  const std::size_t n = st.particles.size();
  if (st.nbr_begin.size() != n + 1 || !valid_row_starts(st.nbr_begin, st.nbr.size()) ||
      st.xi.size() != 3 * st.nbr.size() || st.wall_begin.size() != n + 1 ||
      !valid_row_starts(st.wall_begin, st.wall.size()) || st.wall_xi.size() != 3 * st.wall.size() ||
      st.x0.size() != n || st.y0.size() != n || st.z0.size() != n)
    throw Error("checkpoint: inconsistent neighbour list or history sizes");
  for (std::uint32_t j : st.nbr)
    if (j >= n) throw Error("checkpoint: neighbour index out of range");
  // Every process holds the whole state: each passes the particles it owns, as records.
  const Particles& q = st.particles;
  LocalState local;
  local.step = st.step, local.rebuilds = st.rebuilds, local.time = st.time, local.total = n;
  local.dissipated = st.dissipated;
  std::vector<double>& r = local.records;
  for (std::size_t i = 0; i < n; ++i) {
    if (halo_ && !halo_->owns(q.x[i], q.y[i], q.z[i])) continue;
    ++local.count;
    for_each_array(q, [&](const AlignedVector<double>& a) { r.push_back(a[i]); });
    r.insert(r.end(), {double(q.id[i]), double(q.material[i]), st.x0[i], st.y0[i], st.z0[i],
                       double(st.nbr_begin[i + 1] - st.nbr_begin[i])});
    for (std::uint32_t k = st.nbr_begin[i]; k < st.nbr_begin[i + 1]; ++k)
      r.insert(r.end(), {double(q.id[st.nbr[k]]), st.xi[3 * std::size_t{k}], st.xi[3 * std::size_t{k} + 1],
                         st.xi[3 * std::size_t{k} + 2]});
    r.push_back(double(st.wall_begin[i + 1] - st.wall_begin[i]));
    for (std::uint32_t k = st.wall_begin[i]; k < st.wall_begin[i + 1]; ++k)
      r.insert(r.end(), {double(st.wall[k]), st.wall_xi[3 * std::size_t{k}], st.wall_xi[3 * std::size_t{k} + 1],
                         st.wall_xi[3 * std::size_t{k} + 2]});
  }
  restore(std::move(local));
}

void DemEngine::restore(LocalState st) {
  using L = LocalState;
  const std::vector<double>& r = st.records;
  // The records: their layout, and every value a number the system can take.
  std::vector<std::size_t> at;
  at.reserve(st.count);
  for (std::size_t q = 0; q < r.size();) {
    const std::size_t len = L::record_length(r, q);
    if (len == 0) throw Error("checkpoint: a particle's record is damaged");
    at.push_back(q);
    q += len;
  }
  if (at.size() != st.count) throw Error("checkpoint: the particle count and the records differ");
  if (!std::isfinite(st.time) || st.time < 0.0) throw Error("checkpoint: the time is not a finite number >= 0");
  if (!std::isfinite(st.dissipated)) throw Error("checkpoint: the dissipated energy is not a finite number");
  // (Positions, velocities, radii and masses are checked per particle below, naming it.)
  auto whole = [](double v, double below) { return v >= 0.0 && v < below && v == std::floor(v); };
  auto finite = [](const double* v, std::size_t n) { return std::all_of(v, v + n, [](double x) { return std::isfinite(x); }); };
  constexpr std::size_t kForce = 9;  // fx .. tz in kParticleArrays
  for (const std::size_t q : at) {
    if (!whole(r[q + L::kId], double(kWallTag)) || !whole(r[q + L::kMaterial] + 1.0, 2147483648.0))
      throw Error("checkpoint: a particle id or material is out of range");
    if (!finite(&r[q + kForce], 6)) throw Error("checkpoint: a force or torque is not a finite number");
    if (!finite(&r[q + L::kReference], 3)) throw Error("checkpoint: a reference position is not a finite number");
    const auto partners = static_cast<std::size_t>(r[q + L::kPartners]);
    for (std::size_t k = 0; k < partners; ++k) {
      if (!whole(r[q + L::kPartners + 1 + 4 * k], double(kWallTag))) throw Error("checkpoint: a partner id is out of range");
      if (!finite(&r[q + L::kPartners + 2 + 4 * k], 3)) throw Error("checkpoint: a contact spring is not a finite number");
    }
    const std::size_t w = q + L::kPartners + 1 + 4 * partners;
    for (std::size_t k = 0; k < static_cast<std::size_t>(r[w]); ++k) {
      if (!whole(r[w + 1 + 4 * k], double(s_.walls.size()))) throw Error("checkpoint: wall index out of range");
      if (!finite(&r[w + 2 + 4 * k], 3)) throw Error("checkpoint: a contact spring is not a finite number");
    }
  }

  // The particles with their springs keyed by partner id; the neighbour list is then rebuilt.
  // The results do not depend on when lists are rebuilt (every touching pair is in any list,
  // the sums run in id order, springs follow ids), so the run continues bit for bit on any
  // process count.
  p_ = Particles{};
  for_each_array(p_, [&](AlignedVector<double>& a) { a.resize(at.size()); });
  p_.id.resize(at.size());
  p_.material.resize(at.size());
  hist_.clear();
  for (std::size_t i = 0; i < at.size(); ++i) {
    const double* e = &r[at[i]];
    int f = 0;
    for_each_array(p_, [&](AlignedVector<double>& a) { a[i] = e[f++]; });
    p_.id[i] = static_cast<std::uint32_t>(e[L::kId]);
    p_.material[i] = static_cast<std::int32_t>(e[L::kMaterial]);
    const auto partners = static_cast<std::size_t>(e[L::kPartners]);
    for (std::size_t k = 0; k < partners; ++k) {
      // hist_ holds each spring as the pair's owner (the lower id) sees it.
      const double* pe = e + L::kPartners + 1 + 4 * k;
      const auto partner = static_cast<std::uint32_t>(pe[0]);
      const double owner_view[3] = {-pe[1], -pe[2], -pe[3]};
      hist_.keep(partner, partner > p_.id[i] ? pe + 1 : owner_view);
    }
    const double* w = e + L::kPartners + 1 + 4 * partners;
    for (std::size_t k = 0; k < static_cast<std::size_t>(w[0]); ++k)
      hist_.keep(kWallTag | static_cast<std::uint32_t>(w[1 + 4 * k]), w + 2 + 4 * k);
    hist_.end_row();
  }
  n_own_ = p_.size();
  n_total_ = all_processes(n_own_);
  if (n_total_ != st.total)
    throw CollectiveError("checkpoint: " + std::to_string(n_total_) + " particles were read, the checkpoint holds " +
                          std::to_string(st.total));
  check_particles();
  // Particles inserted after the start may be larger or stiffer than the scene's first ones.
  for (std::size_t i = 0; i < p_.size(); ++i) {
    max_radius_ = std::max(max_radius_, p_.radius[i]);
    dt_critical_ = std::min(dt_critical_, critical_step_of(i));
  }
  if (halo_) max_radius_ = halo_->max(max_radius_), dt_critical_ = -halo_->max(-dt_critical_);  // the same everywhere
  update_range();
  shares_pending_ = false;  // the checkpoint's forces are complete
  kick_pending_ = false;    // and its velocities
  forces_clear_ = false;
  step_ = st.step;
  time_ = st.time;
  dissipated_ = !halo_ || halo_->root() ? st.dissipated : 0.0;  // the whole ledger, once
  rebuild(true);
  rebuilds_ = st.rebuilds;
  // The positions of the last rebuild from the records, found by id: the rebuilds stay at the
  // same steps as in the run that wrote it. The rebuild may have sent particles to other
  // processes (to their owners, or balancing the load): theirs come from the processes that
  // read them.
  std::vector<std::pair<std::uint32_t, std::size_t>> by_id(at.size());
  for (std::size_t i = 0; i < at.size(); ++i) by_id[i] = {static_cast<std::uint32_t>(r[at[i] + L::kId]), at[i]};
  std::sort(by_id.begin(), by_id.end());
  std::vector<double> arrived;  // (id, x0, y0, z0) of the particles read elsewhere
  if (halo_) {
    std::vector<char> owned_now(at.size(), 0);
    for (std::size_t s = 0; s < n_own_; ++s) {
      const auto it = std::lower_bound(by_id.begin(), by_id.end(), std::pair{p_.id[s], std::size_t{0}});
      if (it != by_id.end() && it->first == p_.id[s]) owned_now[static_cast<std::size_t>(it - by_id.begin())] = 1;
    }
    std::vector<double> left;
    for (std::size_t k = 0; k < by_id.size(); ++k)
      if (!owned_now[k]) {
        const double* e = &r[by_id[k].second];
        left.insert(left.end(), {e[L::kId], e[L::kReference], e[L::kReference + 1], e[L::kReference + 2]});
      }
    const std::vector<char> bytes = halo_->all_gather({reinterpret_cast<const char*>(left.data()), left.size() * sizeof(double)});
    arrived.resize(bytes.size() / sizeof(double));
    std::memcpy(arrived.data(), bytes.data(), arrived.size() * sizeof(double));
  }
  std::vector<std::pair<std::uint32_t, std::size_t>> by_id_arrived(arrived.size() / 4);
  for (std::size_t k = 0; k < by_id_arrived.size(); ++k) by_id_arrived[k] = {static_cast<std::uint32_t>(arrived[4 * k]), 4 * k + 1};
  std::sort(by_id_arrived.begin(), by_id_arrived.end());
  for (std::size_t s = 0; s < n_own_; ++s) {
    const double* ref = nullptr;
    if (const auto it = std::lower_bound(by_id.begin(), by_id.end(), std::pair{p_.id[s], std::size_t{0}});
        it != by_id.end() && it->first == p_.id[s])
      ref = &r[it->second + L::kReference];
    else if (const auto a = std::lower_bound(by_id_arrived.begin(), by_id_arrived.end(), std::pair{p_.id[s], std::size_t{0}});
             a != by_id_arrived.end() && a->first == p_.id[s])
      ref = &arrived[a->second];
    if (!ref) throw CollectiveError("checkpoint: particle " + std::to_string(p_.id[s]) + " has no reference position");
    x0_[s] = static_cast<float>(ref[0]), y0_[s] = static_cast<float>(ref[1]), z0_[s] = static_cast<float>(ref[2]);
  }
}

}  // namespace cascade
