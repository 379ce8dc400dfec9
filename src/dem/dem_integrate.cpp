// DemEngine (the sphere DEM behind DemSystem): velocity Verlet (the fused kick passes, drift, domain and blow-up checks) and the step phases.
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

void DemEngine::step() { advance(1); }

void DemEngine::start_step() {
  const bool finish_previous = kick_pending_;  // an open step's last half kick, fused with this one's first
  kick_pending_ = false;
  kick_and_drift(finish_previous);
  compute_forces();
}

void DemEngine::finish_step() {
  const std::size_t bad = kick_pass<true, false>();
  throw_if_blown_up(bad);
}

void DemEngine::advance(std::uint64_t steps, bool leave_open) {
  for (std::uint64_t s = 0; s < steps; ++s) {
    const bool finish_previous = s > 0 || kick_pending_;
    kick_pending_ = false;
    kick_and_drift(finish_previous);
    compute_forces();
  }
  if (steps == 0) return;
  // With a halo the step is always closed: closing later, from one process's accessor, would
  // be a collective call the others do not make.
  if (leave_open && halo_ == nullptr) {
    kick_pending_ = true;
    return;
  }
  // The last step's second half kick, alone; its blow-up check reports this step.
  const std::size_t bad = kick_pass<true, false>();
  throw_if_blown_up(bad);
}

void DemEngine::close_step() {
  if (!kick_pending_) return;
  kick_pending_ = false;
  const std::size_t bad = kick_pass<true, false>();
  throw_if_blown_up(bad);
}

template <bool kSecondHalf, bool kFirstHalf, bool kWrap>
void DemEngine::kick_range(std::size_t b, std::size_t e, double& max_move2, std::size_t& blown, std::size_t& outside) {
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
std::size_t DemEngine::kick_pass(double* max_move2_out, std::size_t* outside_out) {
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

void DemEngine::kick_and_drift(bool finish_previous) {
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
      throw CollectiveError("step " + std::to_string(step_) + ": particle " + std::to_string(who) +
                  " left the domain (reported by the process that owns it)");
    const bool finite = std::isfinite(p.x[bad]) && std::isfinite(p.y[bad]) && std::isfinite(p.z[bad]);
    throw CollectiveError("step " + std::to_string(step_) + ": particle " + std::to_string(p.id[bad]) +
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

void DemEngine::throw_if_blown_up(std::size_t bad) const {
  const Particles& p = p_;
  if (const std::uint64_t who = first_bad(bad); who != kNone) {
    if (bad >= n_own_ || p.id[bad] != who)
      throw CollectiveError("step " + std::to_string(step_) + ": particle " + std::to_string(who) +
                  " blew up (reported by the process that owns it); reduce dt or check the overlaps");
    throw CollectiveError("step " + std::to_string(step_) + ": particle " + std::to_string(p.id[bad]) +
                " blew up: velocity " + vec_text(p.vx[bad], p.vy[bad], p.vz[bad]) + " (limit " +
                std::to_string(s_.max_speed) + " m/s); reduce dt or check the overlaps");
  }
}

std::uint64_t DemEngine::first_bad(std::size_t bad) const {
  // Without a halo: the slot's id. With one: the smallest such id of any process, so that every
  // process stops at the same step with the same particle.
  const std::uint64_t mine = bad < n_own_ ? p_.id[bad] : kNone;
  return halo_ ? halo_->min(mine) : mine;
}

}  // namespace cascade
