// DemSystem: the complete state in id order (gathered over processes) and its restore.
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
#include "dem_system_detail.hpp"

namespace cascade {

using namespace dem_detail;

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
  n_total_ = n;
  check_particles();
  // Particles inserted after the start may be larger or stiffer than the scene's first ones.
  for (std::size_t i = 0; i < p_.size(); ++i) {
    max_radius_ = std::max(max_radius_, p_.radius[i]);
    dt_critical_ = std::min(dt_critical_, critical_step_of(i));
  }
  if (halo_) max_radius_ = halo_->max(max_radius_), dt_critical_ = -halo_->max(-dt_critical_);  // the same everywhere
  update_range();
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
