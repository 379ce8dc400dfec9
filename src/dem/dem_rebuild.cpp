// DemEngine (the sphere DEM behind DemSystem): the neighbour-list rebuild (exchange, reorder into grid order, the half list and its reverse, wall candidates, springs carried over by id).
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

namespace {
// On the axes that do not wrap, the list's grid covers only where the particles are now (a pile
// in the lower half of its box: half the cells), which is all the list needs.
void cut_to(GridSpec& spec, const Box& around) {
  Box box = *spec.domain;
  for (int a = 0; a < 3; ++a) {
    if (spec.periodic[a]) continue;
    box.min[a] = std::max(box.min[a], around.min[a]), box.max[a] = std::min(box.max[a], around.max[a]);
    if (!(box.max[a] >= box.min[a])) box.max[a] = box.min[a];  // (all outside: clamped anyway)
  }
  spec.domain = box;
}
}  // namespace

GridSpec DemEngine::list_grid_spec() const {
  GridSpec spec;
  spec.cell_size = 2.0 * max_radius_ + skin_ + range_;
  spec.domain = s_.domain;
  spec.periodic = s_.periodic;
  return spec;
}

void DemEngine::keep_history() {
  // The springs that are set (contacts), one compact row per owned slot: particle partners by
  // id (each spring as the pair's owner, the lower id, sees it, in the rows of both particles:
  // whichever of them a process owns after the rebuild finds it), then walls tagged
  // kWallTag | wall.
  hist_.clear();
  for (std::size_t i = 0; i < n_own_; ++i) {
    for (std::uint32_t q = rev_begin_[i]; q < rev_begin_[i + 1]; ++q) hist_.keep(p_.id[owner_[rev_[q]]], &xi_[3 * std::size_t{rev_[q]}]);
    for (std::uint32_t k = list_.begin()[i]; k < list_.begin()[i + 1]; ++k) hist_.keep(p_.id[partner_of(list_.index()[k])], &xi_[3 * std::size_t{k}]);
    for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k) hist_.keep(kWallTag | wall_[k], &wall_xi_[3 * std::size_t{k}]);
    hist_.end_row();
  }
}

void DemEngine::broadphase_positions() {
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

void DemEngine::rebuild(bool carry) {
  const std::size_t nw = s_.walls.size();
  // The old spring of the particle now in slot i (it was at index o) with `key`, or none.
  auto carried = [&](std::uint32_t o, std::uint32_t key, double* xi) {
    for (std::uint32_t q = hist_.begin[o]; q < hist_.begin[o + 1]; ++q)
      if (hist_.key[q] == key) {
        std::copy_n(&hist_.xi[3 * std::size_t{q}], 3, xi);
        return;
      }
  };

  GridSpec spec = list_grid_spec();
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
  if (n > 0) cut_to(spec, bounding_box({gx, n}, {gy, n}, {gz, n}));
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
  const double skin = skin_ + range_;  // the list holds pairs within reach of a liquid bridge too
  const std::uint32_t* id = p_.id.data();
  const std::uint32_t* slot = halo_ ? slot_.data() : nullptr;  // grid slot -> slot (null: the same)
  auto listed = [id, n_own](std::uint32_t i, std::uint32_t j) { return id[i] < id[j] && (i < n_own || j < n_own); };
  if (s_.broadphase == BroadPhase::kUniform) {
    // Directed scans of the grid within the largest reach, each pair kept within its own.
    auto at = [slot](std::uint32_t k) { return slot ? slot[k] : k; };
    list_.build_directed(grid_, spec.cell_size, n, at, [&](std::uint32_t i, std::uint32_t j, double r2) {
      const double reach = r[i] + r[j] + skin;
      return r2 <= reach * reach && listed(i, j);
    });
  } else {
    // The multilevel grid finds each pair once (reach = 2 r + skin: neighbours within
    // r_i + r_j + skin).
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
    list_.build_from_levels(multilevel_, n, [&](std::uint32_t i, std::uint32_t j, double) { return listed(i, j); });
  }
  list_.sort_rows([id](std::uint32_t u) { return id[u]; });
  const std::uint32_t* begin = list_.begin();
  // Each entry's owner (the force pass runs over entries), and the reverse list, each row in
  // ascending owner id.
  const std::size_t entries = list_.entries();
  const std::uint32_t* nbr = list_.index();
  resize_with_slack(owner_, entries);
  resize_with_slack(share_at_, entries);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = begin[i]; k < begin[i + 1]; ++k) owner_[k] = static_cast<std::uint32_t>(i);
  rev_begin_.assign(n_own + 1, 0);
  has_share_.assign(n_own, 0);
  std::uint32_t* rbegin = rev_begin_.data();
  for (std::size_t k = 0; k < entries; ++k)
    if (nbr[k] < n_own) ++rbegin[nbr[k] + 1];
  for (std::size_t i = 0; i < n_own; ++i) rbegin[i + 1] += rbegin[i];
  resize_with_slack(rev_, rbegin[n_own]);
  for (std::size_t k = 0; k < entries; ++k)
    if (nbr[k] < n_own) rev_[rbegin[nbr[k]]++] = static_cast<std::uint32_t>(k);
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
    std::uint32_t* list = list_.mutable_index();
    // The springs are kept as the pair's owner sees them, in both particles' rows of hist_: a
    // ghost's row finds its spring in the owned partner's.
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        for (std::uint32_t k = begin[i]; k < begin[i + 1]; ++k) {
          double* xi = &xi_[3 * std::size_t{k}];
          const std::uint32_t j = list[k];
          if (i < n_own)
            carried(from[i], id[j], xi);  // from[i]: the index particle i had before the reordering
          else
            carried(from[j], id[i], xi);
          if ((std::bit_cast<std::uint64_t>(xi[0]) | std::bit_cast<std::uint64_t>(xi[1]) |
               std::bit_cast<std::uint64_t>(xi[2])) != 0)
            list[k] |= kSpringSet;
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
      if (!wall_active_[w]) continue;
      const Wall& wall = s_.walls[w];
      const double dist = (p_.x[i] - wall.point[0]) * wall.normal[0] + (p_.y[i] - wall.point[1]) * wall.normal[1] +
                          (p_.z[i] - wall.point[2]) * wall.normal[2];
      if (dist < p_.radius[i] + skin_ + range_) wall_.push_back(static_cast<std::uint32_t>(w));
    }
    wall_begin_[i + 1] = static_cast<std::uint32_t>(wall_.size());
  }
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
  finish_list();
  ++rebuilds_;
}

void DemEngine::finish_list() {
  near_wall_.clear();
  for (std::size_t i = 0; i < n_own_; ++i)
    if (wall_begin_[i] != wall_begin_[i + 1]) near_wall_.push_back(static_cast<std::uint32_t>(i));
  resize_with_slack(share_at_, list_.entries());
  has_share_.assign(n_own_, 0);
  give_back_shares();
  prepare_pair_strategy();
  ++list_version_;
}

bool DemEngine::rebuild_on_backend() {
  // The same grid as rebuild(): its cell, the domain cut to the particles' bounding box (from the
  // backend) on the axes that do not wrap, the same layout for this many particles.
  if (halo_ || s_.broadphase != BroadPhase::kUniform || !backend_->can_rebuild() || n_own_ == 0) return false;
  GridSpec spec = list_grid_spec();
  Box around;
  backend_->bounds(around.min.data(), around.max.data());
  cut_to(spec, around);
  const gpu::GridLayout layout = UniformGrid::layout_for(*spec.domain, spec, n_own_);
  backend_->rebuild(layout, spec.cell_size * spec.cell_size, skin_ + range_);
  return true;
}

void DemEngine::adopt_backend_list(std::uint64_t builds) {
  // Sized by the backend's list, then every array of the view filled from it.
  const StepBackend::ListSizes z = backend_->list_sizes();
  const std::size_t n = n_own_;
  list_.resize_rows(n, z.entries);
  resize_with_slack(owner_, z.entries);
  rev_begin_.resize(n + 1);
  resize_with_slack(rev_, z.entries);
  resize_with_slack(xi_, 3 * std::size_t{z.entries});
  wall_begin_.resize(n + 1);
  wall_.resize(z.candidates);
  resize_with_slack(wall_xi_, 3 * std::size_t{z.candidates});
  x0_.resize(n), y0_.resize(n), z0_.resize(n);
  backend_->download_list(step_view(false));
  finish_list();
  rebuilds_ += builds;
  list_version_ += builds - 1;  // (finish_list counted one)
}

}  // namespace cascade
