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

#define CASCADE_SIMD_KERNELS "kick.inl"
#include "cascade/core/simd_foreach_target.inl"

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
  if (backend_) {
    close_step();
    advance_on_backend(steps);
    return;
  }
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
  Particles& p = p_;
  const dem_detail::KickArrays arrays{p.x.data(),  p.y.data(),  p.z.data(),  p.vx.data(), p.vy.data(),
                                      p.vz.data(), p.wx.data(), p.wy.data(), p.wz.data(), p.fx.data(),
                                      p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data(),
                                      p.inv_mass.data(), p.inv_inertia.data(), x0_.data(), y0_.data(), z0_.data(),
                                      n_own_, s_.dt, &s_.domain, {s_.periodic[0], s_.periodic[1], s_.periodic[2]},
                                      {period_[0], period_[1], period_[2]},
                                      {inv_period_[0], inv_period_[1], inv_period_[2]},
                                      {s_.gravity[0], s_.gravity[1], s_.gravity[2]}, s_.max_speed};
  // The integrator's loop, vectorised for the active SIMD target (kick.inl): the same bits on
  // every target (element-wise arithmetic, exact max/min reductions, no fused operations).
  simd::with_active_target([&](auto target) {
    KickKernels<decltype(target)::value>::template kick<kSecondHalf, kFirstHalf, kWrap>(arrays, b, e, max_move2, blown,
                                                                                       outside);
  });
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
  // Each particle's kick is its own, so the two workers of a segment take its tiles from both
  // ends until they meet (core/meeting_tiles.hpp); the segments, one per pair of workers, follow
  // the measured times (the shares sit where the pile is dense).
  kick_chunks_.prepare(n, tile_segments(workers));
  kick_tiles_.start(workers, kick_chunks_);
#pragma omp parallel for reduction(max : max_move2) reduction(min : blown, outside) num_threads(workers) schedule(static)
  for (int w = 0; w < workers; ++w) {
    const double start = omp_get_wtime();
    for (IndexRange r; kick_tiles_.take(w, kTile, r);)
      for (std::size_t b = r.begin; b < r.end; b += kTile) {
        const std::size_t e = std::min(r.end, b + kTile);
        if (add) add_shares(b, e);
        if (any_periodic_)
          kick_range<kSecondHalf, kFirstHalf, true>(b, e, max_move2, blown, outside);
        else
          kick_range<kSecondHalf, kFirstHalf, false>(b, e, max_move2, blown, outside);
      }
    kick_tiles_.finished(w, omp_get_wtime() - start);
  }
  kick_tiles_.record(kick_chunks_);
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
  throw_if_outside(bad);
  if (halo_) max_move2 = halo_->max(max_move2);  // every process rebuilds at the same steps
  if (s_.rebuild_every_step || !(max_move2 <= move_limit2_)) {
    keep_history();
    rebuild(true);
  } else if (halo_) {
    halo_->refresh(p_);
  }
}

void DemEngine::set_step_backend(std::shared_ptr<StepBackend> backend) {
  if (backend && halo_) throw Error("a step backend (GPU) runs one process; this system has a halo (mpirun)");
  backend_ = std::move(backend);
}

void DemEngine::advance_on_backend(std::uint64_t steps) {
  // advance()'s steps with the bodies on the backend: the same decisions in the same order
  // (the previous step's blow-up check, the step count, the domain check, the rebuild test), the
  // rebuilds on the backend (on the host where it cannot), the particles brought back for an
  // error and at the end. Always closed.
  if (steps == 0) return;
  StepBackend& device = *backend_;
  const bool ledger = s_.energy_ledger;
  if (ledger && step_dissipated_.size() < n_own_) resize_with_slack(step_dissipated_, n_own_);
  dem::StepView view = step_view(false);
  device.upload(view);
  const dem::KickConstants k = kick_constants();
  std::uint64_t built_there = 0;  // rebuilds on the backend since the host last took its list
  // The backend's particles into the host's arrays, with its order and list where it rebuilt.
  auto take_back = [&] {
    if (built_there == 0) return device.download(view);
    adopt_backend_list(built_there);
    built_there = 0;
    view = step_view(false);
  };
  for (std::uint64_t s = 0; s < steps; ++s) {
    const StepBackend::KickResult r = device.kick(s > 0, true, any_periodic_, k);
    if (r.blown < n_own_) take_back(), throw_if_blown_up(r.blown);
    ++step_;
    time_ += s_.dt;
    if (r.outside < n_own_) take_back(), throw_if_outside(r.outside);
    if (s_.rebuild_every_step || !(r.max_move2 <= move_limit2_)) {
      if (rebuild_on_backend()) {
        ++built_there;
      } else {
        take_back();
        keep_history();
        rebuild(true);
        view = step_view(false);
        device.upload(view);
      }
    }
    device.forces(ledger);
    if (ledger) device.download_dissipated(step_dissipated_.data()), add_to_ledger();  // summed in slot order, as here
  }
  const StepBackend::KickResult r = device.kick(true, false, any_periodic_, k);
  take_back();
  throw_if_blown_up(r.blown);
}

void DemEngine::throw_if_outside(std::size_t bad) const {
  const Particles& p = p_;
  if (const std::uint64_t who = first_bad(bad); who != kNone) {
    if (bad >= n_own_ || p.id[bad] != who)
      throw CollectiveError("step " + std::to_string(step_) + ": particle " + std::to_string(who) +
                  " left the domain (reported by the process that owns it)");
    const bool finite = std::isfinite(p.x[bad]) && std::isfinite(p.y[bad]) && std::isfinite(p.z[bad]);
    throw CollectiveError("step " + std::to_string(step_) + ": particle " + std::to_string(p.id[bad]) +
                (finite ? " left the domain at " : " has a non-finite position ") + vec_text(p.x[bad], p.y[bad], p.z[bad]));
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
