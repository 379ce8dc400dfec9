// DemEngine (the sphere DEM behind DemSystem): the force pass (spatial strategy: list entries in batches for the SIMD law, shares for the partners; pairs strategy: each pair once, then summed) and wall contacts.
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
#include "contact_batch_targets.hpp"
#include "dem_system_detail.hpp"

namespace cascade {

using namespace dem_detail;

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
                                                                  double* xi, double dt, bool ledger = false) {
  contact::ContactPoint<double> in = contact::sphere_pair<double>(
      {d[0], d[1], d[2]}, d2, {a.vx[i], a.vy[i], a.vz[i]}, {a.wx[i], a.wy[i], a.wz[i]}, a.radius[i], a.inv_mass[i],
      a.inv_inertia[i], {a.vx[j], a.vy[j], a.vz[j]}, {a.wx[j], a.wy[j], a.wz[j]}, a.radius[j], a.inv_mass[j],
      a.inv_inertia[j]);
  return contact_force(law, lin, c, in, xi, dt, ledger);
}

}  // namespace

dem_detail::ContactSources DemEngine::contact_sources() {
  const Particles& p = p_;
  return {p.vx.data(), p.vy.data(), p.vz.data(), p.wx.data(), p.wy.data(), p.wz.data(), p.radius.data(),
          p.inv_mass.data(), p.inv_inertia.data(), p.material.data(), coefficients_.data(),
          static_cast<std::int32_t>(nm_ + 1), xi_.data()};
}

void DemEngine::init_forces(std::size_t b, std::size_t e) {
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
  if (s_.energy_ledger) std::fill(step_dissipated_.begin() + b, step_dissipated_.begin() + e, 0.0);
  if (s_.law == ContactLaw::kHertzMindlin)
    batched_wall_contacts<ContactLaw::kHertzMindlin>(b, e);
  else
    batched_wall_contacts<ContactLaw::kLinear>(b, e);
}

template <ContactLaw kLaw>
void DemEngine::batched_wall_contacts(std::size_t b, std::size_t e) {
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
  const bool ledger = s_.energy_ledger;
  auto flush = [&] {
    double* wall_springs = wall_xi_.data();
    simd::with_active_target([&](auto target) {
      using K = ContactKernels<decltype(target)::value>;
      if (any_extras_)
        ledger ? K::template walls<kLaw, true, true>(batch, src, wall_springs, s_.linear, s_.dt)
               : K::template walls<kLaw, true, false>(batch, src, wall_springs, s_.linear, s_.dt);
      else
        ledger ? K::template walls<kLaw, false, true>(batch, src, wall_springs, s_.linear, s_.dt)
               : K::template walls<kLaw, false, false>(batch, src, wall_springs, s_.linear, s_.dt);
    });
    for (int l = 0; l < batch.count; ++l) {
      const std::size_t i = batch.i[l];
      fx[i] += batch.force[0][l], fy[i] += batch.force[1][l], fz[i] += batch.force[2][l];
      tx[i] += batch.torque[0][l], ty[i] += batch.torque[1][l], tz[i] += batch.torque[2][l];
      if (ledger) step_dissipated_[i] += batch.dissipated[l];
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
      if (!(overlap > -range_)) {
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
std::size_t DemEngine::scan_entries(std::size_t b, std::size_t e, std::size_t& pos, std::size_t& end) {
  // The law, the periodic wrap and the liquid bridges' reach as template arguments: the hot
  // loop tests none of them.
  constexpr ContactLaw kHertz = ContactLaw::kHertzMindlin, kLinear = ContactLaw::kLinear;
  if (range_ > 0.0) {
    if (s_.law == kHertz)
      return any_periodic_ ? scan_entries<kOwnedRows, kHertz, true, true>(b, e, pos, end)
                           : scan_entries<kOwnedRows, kHertz, false, true>(b, e, pos, end);
    return any_periodic_ ? scan_entries<kOwnedRows, kLinear, true, true>(b, e, pos, end)
                         : scan_entries<kOwnedRows, kLinear, false, true>(b, e, pos, end);
  }
  if (s_.law == kHertz)
    return any_periodic_ ? scan_entries<kOwnedRows, kHertz, true, false>(b, e, pos, end)
                         : scan_entries<kOwnedRows, kHertz, false, false>(b, e, pos, end);
  return any_periodic_ ? scan_entries<kOwnedRows, kLinear, true, false>(b, e, pos, end)
                       : scan_entries<kOwnedRows, kLinear, false, false>(b, e, pos, end);
}

template <bool kOwnedRows, ContactLaw kLaw, bool kWrap, bool kBridges>
std::size_t DemEngine::scan_entries(std::size_t b, std::size_t e, std::size_t& pos, std::size_t& end) {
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
  std::uint32_t* __restrict list = list_.mutable_index();
  const std::uint32_t* __restrict owner = owner_.data();
  double* __restrict springs = xi_.data();
  const std::size_t capacity = shares_.size() / 6, n_own = n_own_;
  const double L[3] = {period_[0], period_[1], period_[2]};
  const double iL[3] = {inv_period_[0], inv_period_[1], inv_period_[2]};
  const double range = range_;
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
    double reach = pr[i] + pr[j];
    if constexpr (kBridges) reach += range;  // pairs apart within a liquid bridge's reach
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
      // The spring is one in some nine entries' (the touching ones, on the benchmark's pile): a
      // line from memory that the kernel would wait on (a quarter of its time, measured); asked
      // for now, it arrives while the scan fills the batch.
      __builtin_prefetch(springs + 3 * k, 1);
      __builtin_prefetch(springs + 3 * k + 2, 1);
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
void DemEngine::contact_batch(dem_detail::ContactBatch& b) {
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
  // Without rolling friction anywhere the kernel leaves out its square root and divisions;
  // without the ledger, the dissipated energy. A pair's energy is its owner's (a ghost row's
  // pairs are its own process's).
  const bool ledger = kOwnedRows && s_.energy_ledger;
  simd::with_active_target([&](auto target) {
    using K = ContactKernels<decltype(target)::value>;
    if (any_extras_)
      ledger ? K::template pairs<kLaw, true, true>(b, src, s_.linear, s_.dt)
             : K::template pairs<kLaw, true, false>(b, src, s_.linear, s_.dt);
    else
      ledger ? K::template pairs<kLaw, false, true>(b, src, s_.linear, s_.dt)
             : K::template pairs<kLaw, false, false>(b, src, s_.linear, s_.dt);
  });
  if (ledger)
    for (int l = 0; l < count; ++l) step_dissipated_[b.i[l]] += b.dissipated[l];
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

void DemEngine::add_shares(std::size_t b, std::size_t e) {
  // After every row: the shares of the pairs this particle is the partner of, by owner id
  // (kSpringSet now says exactly which entries touch).
  const std::uint32_t* __restrict rev_begin = rev_begin_.data();
  const std::uint32_t* __restrict rev = rev_.data();
  const std::uint32_t* __restrict list = list_.index();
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

void DemEngine::add_to_ledger() {
  if (!s_.energy_ledger) return;
  double sum = 0;  // in slot order, one thread: the same on any thread count
  for (std::size_t i = 0; i < n_own_; ++i) sum += step_dissipated_[i];
  dissipated_ += sum;
}

void DemEngine::compute_forces() {
  const std::size_t n_own = n_own_, n = p_.size();  // rows: the owned, then the ghosts (with a halo)
  if (s_.energy_ledger && step_dissipated_.size() < n_own) resize_with_slack(step_dissipated_, n_own);  // after growth only
  if (s_.strategy == ForceStrategy::kPairs) {
    pair_strategy_forces();
    add_to_ledger();
    return;
  }
  // Contacts are where the pile is dense, so equal chunks of rows are unequal work (1.8 : 1 seen
  // on the benchmark's settling box): the two workers of a pair take tiles of rows from both
  // ends of their segment until they meet (core/meeting_tiles.hpp), and the segments follow the
  // measured times. Each particle's sums are in an order fixed by ids, so which worker computes
  // a row cannot change a result.
  const int workers = workers_for(n_own);
  force_chunks_.prepare(n_own, tile_segments(workers));
  force_tiles_.start(workers, force_chunks_);
  resume_.resize(static_cast<std::size_t>(workers));
  // Worker w's ghost entries (a halo's): its share of the ghost rows, after the owned rows.
  const std::uint32_t* row = list_.begin();
  auto ghost_entries = [&](int w) {
    const IndexRange r = chunk_of(n - n_own, workers, w);
    return IndexRange{row[n_own + r.begin], row[n_own + r.end]};
  };
  for (int w = 0; w < workers; ++w) resume_[static_cast<std::size_t>(w)] = {0, 0, ghost_entries(w).begin, 0, 0};
  // A pile that settles after an impact may not rebuild for a long time: the store is also
  // looked at every kStoreCheck steps (here, where no share is pending).
  if (++steps_since_store_check_ >= kStoreCheck) give_back_shares();
  if (shares_.empty()) resize_with_slack(shares_, 6 * (list_.entries() / 8 + kShareBlock * static_cast<std::size_t>(workers)));
  share_next_ = 0;
  constexpr std::size_t kRowTile = 256;
  for (;;) {
    run_workers(workers, [&](int w) {
      // A copy of its own: the workers' entries share cache lines, and the scan moves its share
      // position at every touching contact (in place, the line went back and forth between the
      // cores: 3 % of a two-thread step, measured). next: the entries left of the tile in hand,
      // the next ghost entry, the worker's block of the share store.
      std::array<std::size_t, 5> next = resume_[static_cast<std::size_t>(w)];
      const double start = omp_get_wtime();
      bool full = false;
      for (;;) {
        if (next[0] == next[1]) {
          IndexRange rows;
          if (!force_tiles_.take(w, kRowTile, rows)) break;
          init_forces(rows.begin, rows.end);
          next[0] = row[rows.begin], next[1] = row[rows.end];
        }
        next[0] = scan_entries<true>(next[0], next[1], next[3], next[4]);
        if ((full = next[0] != next[1])) break;
      }
      if (!full) next[2] = scan_entries<false>(next[2], ghost_entries(w).end, next[3], next[4]);
      resume_[static_cast<std::size_t>(w)] = next;
      force_tiles_.finished(w, omp_get_wtime() - start);
    });
    bool done = true;
    for (int w = 0; w < workers; ++w) {
      const auto& next = resume_[static_cast<std::size_t>(w)];
      done = done && next[0] == next[1] && next[2] == ghost_entries(w).end;
    }
    if (done) break;
    // The store was full: grow it (keeping the shares written) by an eighth and finish the
    // entries left (each worker its tile in hand, then the tiles untaken). Its capacity is
    // memory a dense pile keeps: rebuild() gives back what a passing peak left (docs/dem.md).
    const std::size_t need = share_next_ + share_next_ / 8 + kShareBlock * static_cast<std::size_t>(workers);
    shares_.reserve(6 * need);
    shares_.resize(6 * need);
  }
  force_tiles_.record(force_chunks_);
  share_peak_ = std::max(share_peak_, share_next_);
  add_to_ledger();
  forces_clear_ = false;
  shares_pending_ = true;  // added by the next second half kick (kick_pass), or finish_forces()
  force_chunks_.rebalance();
}

void DemEngine::pair_strategy_forces() {
  // Each pair once, then per particle the same sums as the spatial strategy, in the same order:
  // the bodies a GPU runs (dem/dem_bodies.hpp), one call per entry, then one per particle.
  // Without a halo (refused for this strategy): every slot is owned.
  const dem::StepView v = step_view(true);
  const bool ledger = s_.energy_ledger;
  parallel_for(v.entries, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t k = b; k < e; ++k) ledger ? dem::pair_entry<true>(k, v) : dem::pair_entry<false>(k, v);
  });
  parallel_for(v.n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) ledger ? dem::particle_sums<true>(i, v) : dem::particle_sums<false>(i, v);
  });
}

dem::KickConstants DemEngine::kick_constants() const {
  const bool wrap[3] = {s_.periodic[0], s_.periodic[1], s_.periodic[2]};
  return dem::kick_constants(s_.dt, s_.domain.min.data(), s_.domain.max.data(), wrap, period_, inv_period_,
                             s_.gravity.data(), s_.max_speed);
}

dem::StepView DemEngine::step_view(bool scratch) {
  plane_walls_.resize(s_.walls.size());
  for (std::size_t w = 0; w < s_.walls.size(); ++w) {
    const Wall& wall = s_.walls[w];
    PlaneWall& out = plane_walls_[w];
    for (int a = 0; a < 3; ++a) out.point[a] = wall.point[a], out.normal[a] = wall.normal[a];
    out.column = wall.material >= 0 ? wall.material : static_cast<std::int32_t>(nm_);
  }
  const std::size_t entries = list_.entries();
  if (scratch && entry_force_.size() < 12 * entries) resize_with_slack(entry_force_, 12 * entries);
  if (scratch && s_.energy_ledger && entry_dissipated_.size() < entries) resize_with_slack(entry_dissipated_, entries);
  Particles& p = p_;
  dem::StepView v;
  v.n = static_cast<std::uint32_t>(n_own_);
  v.entries = static_cast<std::uint32_t>(entries);
  v.p = {p.x.data(),  p.y.data(),  p.z.data(),  p.vx.data(),     p.vy.data(),     p.vz.data(),
         p.wx.data(), p.wy.data(), p.wz.data(), p.fx.data(),     p.fy.data(),     p.fz.data(),
         p.tx.data(), p.ty.data(), p.tz.data(), p.radius.data(), p.inv_mass.data(), p.inv_inertia.data(),
         p.material.data(), x0_.data(), y0_.data(), z0_.data()};
  v.row_begin = list_.begin(), v.partner = list_.index(), v.owner = owner_.data();
  v.rev_begin = rev_begin_.data(), v.rev = rev_.data();
  v.spring = xi_.data();
  v.entry = scratch ? entry_force_.data() : nullptr;  // a backend has its own
  v.entry_dissipated = scratch ? entry_dissipated_.data() : nullptr, v.dissipated = step_dissipated_.data();
  v.wall_begin = wall_begin_.data(), v.wall = wall_.data(), v.wall_spring = wall_xi_.data();
  v.walls = plane_walls_.data(), v.wall_count = static_cast<std::uint32_t>(plane_walls_.size());
  v.id = p.id.data(), v.wall_active = wall_active_.data();
  v.coefficients = coefficients_.data(), v.columns = static_cast<std::int32_t>(nm_ + 1);
  v.law = s_.law, v.linear = s_.linear, v.dt = s_.dt, v.range = range_;
  v.wrap = any_periodic_;
  for (int a = 0; a < 3; ++a) v.period[a] = period_[a], v.inv_period[a] = inv_period_[a];
  return v;
}

void DemEngine::prepare_pair_strategy() {
  if (s_.strategy != ForceStrategy::kPairs) return;
  resize_with_slack(entry_force_, 12 * list_.entries());
  if (s_.energy_ledger) resize_with_slack(entry_dissipated_, list_.entries());
}

std::vector<DemEngine::ContactRecord> DemEngine::contact_records(bool walls_only, RecordScope scope) const {
  std::vector<ContactRecord> out;
  const Particles& p = p_;
  const ContactArrays arrays(p);
  const std::uint32_t* nbr = list_.index();
  auto split = [](ContactRecord& c, const auto& f) {
    const Vec3 force{f.x, f.y, f.z};
    const double fn = dot(force, c.normal);
    c.normal_force = mul(c.normal, fn);
    c.tangential_force = sub(force, c.normal_force);
  };
  // A ghost's row lists its owned partners (the pairs whose lower id another process owns).
  const std::size_t rows = scope == RecordScope::kOwnedParticles && !walls_only ? p.size() : n_own_;
  for (std::size_t i = 0; i < rows; ++i) {
    const double ri = p.radius[i];
    for (std::uint32_t k = list_.begin()[i]; k < (walls_only ? list_.begin()[i] : list_.begin()[i + 1]); ++k) {
      const std::uint32_t j = partner_of(nbr[k]);
      if (i >= n_own_ && j >= n_own_) continue;
      double d[3] = {p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};
      min_image(d);
      const double d2 = dot(d, d), reach = ri + p.radius[j];
      if (!(d2 < reach * reach)) continue;
      double xi[3] = {xi_[3 * std::size_t{k}], xi_[3 * std::size_t{k} + 1], xi_[3 * std::size_t{k} + 2]};
      const auto f = particle_contact(arrays, i, j, d, d2, coefficients(p.material[i], p.material[j]), s_.law, s_.linear,
                                      xi, 0.0);  // dt 0: the spring as the last step left it
      ContactRecord c;
      const double dist = std::sqrt(d2);
      c.id = p.id[i], c.partner = p.id[j];
      c.overlap = reach - dist;
      c.normal = dist > 0 ? Vec3{d[0] / dist, d[1] / dist, d[2] / dist} : Vec3{0, 0, 1};
      c.point = add({p.x[i], p.y[i], p.z[i]}, mul(c.normal, ri - 0.5 * c.overlap));
      split(c, f.force);
      out.push_back(c);
    }
    if (i >= n_own_) continue;  // a ghost's walls are its owner's
    for (std::uint32_t k = wall_begin_[i]; k < wall_begin_[i + 1]; ++k) {
      const Wall& wall = s_.walls[wall_[k]];
      const double rel[3] = {p.x[i] - wall.point[0], p.y[i] - wall.point[1], p.z[i] - wall.point[2]};
      const double overlap = ri - dot(rel, wall.normal.data());
      if (!(overlap > 0.0)) continue;
      double xi[3] = {wall_xi_[3 * std::size_t{k}], wall_xi_[3 * std::size_t{k} + 1], wall_xi_[3 * std::size_t{k} + 2]};
      contact::ContactPoint<double> in = contact::sphere_on_fixed<double>(
          overlap, {wall.normal[0], wall.normal[1], wall.normal[2]}, {p.vx[i], p.vy[i], p.vz[i]},
          {p.wx[i], p.wy[i], p.wz[i]}, ri, p.inv_mass[i], p.inv_inertia[i]);
      const PairCoefficients& pc = coefficients(p.material[i], wall.material >= 0 ? wall.material : static_cast<int>(nm_));
      const auto f = contact_force(s_.law, s_.linear, pc, in, xi, 0.0);
      ContactRecord c;
      c.id = p.id[i], c.kind = ContactRecord::Partner::kPlane, c.partner = wall_[k];
      c.overlap = overlap;
      c.normal = {-wall.normal[0], -wall.normal[1], -wall.normal[2]};
      c.point = add({p.x[i], p.y[i], p.z[i]}, mul(c.normal, ri - 0.5 * overlap));
      split(c, f.force);
      out.push_back(c);
    }
  }
  if (halo_ && scope == RecordScope::kGathered) {
    // Every process's records on the first (each pair is in the row of its lower id, which one
    // process owns: none twice), as 16 doubles each (ids below 2^31 are exact).
    constexpr std::size_t kDoubles = 16;
    std::vector<double> mine;
    mine.reserve(out.size() * kDoubles);
    for (const ContactRecord& c : out) {
      mine.insert(mine.end(), {double(c.id), double(static_cast<int>(c.kind)), double(c.partner), c.overlap});
      for (const Vec3* v : {&c.point, &c.normal, &c.normal_force, &c.tangential_force}) mine.insert(mine.end(), v->begin(), v->end());
    }
    const std::vector<char> bytes = halo_->gather({reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(double)});
    out.clear();
    if (!halo_->root()) return out;
    std::vector<double> all(bytes.size() / sizeof(double));
    std::memcpy(all.data(), bytes.data(), all.size() * sizeof(double));
    for (std::size_t q = 0; q + kDoubles <= all.size(); q += kDoubles) {
      ContactRecord c;
      c.id = static_cast<std::uint32_t>(all[q]), c.kind = static_cast<ContactRecord::Partner>(static_cast<int>(all[q + 1]));
      c.partner = static_cast<std::uint32_t>(all[q + 2]), c.overlap = all[q + 3];
      std::size_t at = q + 4;
      for (Vec3* v : {&c.point, &c.normal, &c.normal_force, &c.tangential_force})
        for (double& x : *v) x = all[at++];
      out.push_back(c);
    }
  }
  std::sort(out.begin(), out.end(), [](const ContactRecord& a, const ContactRecord& b) {
    if (a.id != b.id) return a.id < b.id;
    return a.kind != b.kind ? a.kind < b.kind : a.partner < b.partner;
  });
  return out;
}

}  // namespace cascade
