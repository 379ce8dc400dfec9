// DemEngine (the sphere DEM behind DemSystem): particles added and removed, walls and materials changed between steps (insertion,
// outlets, staged runs).
#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "cascade/core/error.hpp"
#include "dem_engine.hpp"
#include "dem_system_detail.hpp"

namespace cascade {

using dem_detail::check_material;

std::size_t DemEngine::all_processes(std::size_t count) const {
  double v[1] = {double(count)};
  if (halo_) halo_->sum(v);
  return static_cast<std::size_t>(v[0]);
}

void DemEngine::add_particles(const Particles& added) {
  // With a halo every process calls this at the same boundary (with the new particles it owns,
  // perhaps none): the lists are rebuilt together.
  if (added.size() == 0 && !halo_) return;
  // The springs by slot, then the new particles with empty rows (owned: before the ghosts); on
  // any error the system is restored as it was.
  keep_history();
  p_.truncate(n_own_);
  const std::size_t before = p_.size();
  if (retain_replaced_) {
    // Growth would free the arrays views were taken on: new ones instead, the old kept.
    std::size_t room = std::min(p_.id.capacity(), p_.material.capacity());
    for_each_array(p_, [&](const AlignedVector<double>& a) { room = std::min(room, a.capacity()); });
    if (room < before + added.size()) {
      Particles grown = p_;
      const std::size_t capacity = 2 * (before + added.size());
      for_each_array(grown, [&](AlignedVector<double>& a) { a.reserve(capacity); });
      grown.id.reserve(capacity), grown.material.reserve(capacity);
      retired_.push_back(std::move(p_));
      p_ = std::move(grown);
    }
  }
  const std::size_t rows_before = hist_.begin.size();
  const double max_radius_before = max_radius_, dt_critical_before = dt_critical_;
  std::string refused;
  try {
    for (std::size_t i = 0; i < added.size(); ++i) {
      p_.append(added, i);
      hist_.end_row();
    }
    n_own_ = p_.size();
    check_particles();
    for (std::size_t i = before; i < p_.size(); ++i) {
      max_radius_ = std::max(max_radius_, p_.radius[i]);
      dt_critical_ = std::min(dt_critical_, critical_step_of(i));
    }
  } catch (const Error& e) {
    refused = e.what();
  }
  if (halo_) {  // every process learns whether one refused, and the largest and stiffest particle
    if (halo_->max(refused.empty() ? 0.0 : 1.0) > 0 && refused.empty()) refused = "another process refused an inserted particle";
    max_radius_ = halo_->max(max_radius_), dt_critical_ = -halo_->max(-dt_critical_);
  }
  try {
    if (!refused.empty()) throw Error(refused);
    update_range();
    check_time_step();
    for (int a = 0; a < 3; ++a)
      if (s_.periodic[a] && 2.0 * (2.0 * max_radius_ + skin_) > s_.domain.max[a] - s_.domain.min[a])
        throw Error("domain: a periodic extent must be at least twice the largest diameter plus the skin");
  } catch (const Error& e) {
    p_.truncate(before);
    hist_.begin.resize(rows_before);
    n_own_ = before;
    max_radius_ = max_radius_before, dt_critical_ = dt_critical_before;
    update_range();
    if (!halo_) throw;
    rebuild(true);  // the ghosts back
    throw CollectiveError(e.what());
  }
  n_total_ += all_processes(added.size());
  rebuild(true);
}

void DemEngine::remove_particles(std::span<const std::uint32_t> ids) {
  // With a halo every process calls this at the same boundary (with the ids it owns, perhaps
  // none): the lists are rebuilt together.
  if (ids.empty() && !halo_) return;
  std::vector<std::uint32_t> gone(ids.begin(), ids.end());
  std::sort(gone.begin(), gone.end());
  keep_history();
  // Compact the particles and their rows of springs; a partner's spring with a removed
  // particle is keyed by its id and finds no one at the rebuild.
  CarriedHistory kept;
  std::size_t to = 0;
  for (std::size_t i = 0; i < n_own_; ++i) {
    if (std::binary_search(gone.begin(), gone.end(), p_.id[i])) continue;
    for (std::uint32_t q = hist_.begin[i]; q < hist_.begin[i + 1]; ++q) kept.keep(hist_.key[q], &hist_.xi[3 * std::size_t{q}], false);
    kept.end_row();
    if (to != i) p_.copy_slot(i, to);
    ++to;
  }
  if (to == n_own_ && !halo_) return;  // none of them here
  const std::size_t removed = n_own_ - to;
  p_.truncate(to);
  hist_ = std::move(kept);
  n_own_ = to;
  n_total_ -= all_processes(removed);
  rebuild(true);
}

void DemEngine::set_wall_active(std::size_t wall, bool active) {
  if (wall >= s_.walls.size()) throw Error("no plane wall " + std::to_string(wall));
  if ((wall_active_[wall] != 0) == active) return;
  keep_history();
  wall_active_[wall] = active ? 1 : 0;
  rebuild(true);  // the wall candidates without it (its springs are not carried) or with it
}

void DemEngine::set_material(std::size_t index, const Material& m) {
  if (index >= s_.materials.size()) throw Error("no material " + std::to_string(index));
  const Material& old = s_.materials[index];
  if (m.density != old.density || m.youngs_modulus != old.youngs_modulus || m.poisson_ratio != old.poisson_ratio)
    throw Error("material " + old.name + ": density and elastic constants cannot change during a run");
  check_material(m, index);
  s_.materials[index] = m;
  const double range = range_;
  compute_coefficients();
  if (range_ != range) {  // a longer (or shorter) bridge: the list's reach follows
    keep_history();
    rebuild(true);
  }
}

std::vector<std::size_t> DemEngine::owned_slots(std::span<const std::uint32_t> ids, std::size_t values,
                                                const char* what) const {
  if (values != 3 * ids.size())
    throw Error(std::string(what) + ": " + std::to_string(values) + " values for " + std::to_string(ids.size()) +
                " particles (three per particle are needed)");
  std::unordered_map<std::uint32_t, std::size_t> slot;
  slot.reserve(n_own_);
  for (std::size_t i = 0; i < n_own_; ++i) slot.emplace(p_.id[i], i);
  std::vector<std::size_t> at(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const auto it = slot.find(ids[k]);
    if (it == slot.end()) throw Error(std::string(what) + ": no particle has id " + std::to_string(ids[k]));
    at[k] = it->second;
  }
  return at;
}

void DemEngine::set_velocities(std::span<const std::uint32_t> ids, std::span<const double> v) {
  const std::vector<std::size_t> at = owned_slots(ids, v.size(), "velocities");
  for (std::size_t k = 0; k < ids.size(); ++k) {  // every check before anything changes
    const double* u = &v[3 * k];
    if (!std::isfinite(u[0]) || !std::isfinite(u[1]) || !std::isfinite(u[2]))
      throw Error("velocities: particle " + std::to_string(ids[k]) + ": the velocity is not a finite number");
    if (std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) > s_.max_speed)
      throw Error("velocities: particle " + std::to_string(ids[k]) + ": the speed is above max_speed (" +
                  std::to_string(s_.max_speed) + " m/s)");
  }
  for (std::size_t k = 0; k < ids.size(); ++k)
    p_.vx[at[k]] = v[3 * k], p_.vy[at[k]] = v[3 * k + 1], p_.vz[at[k]] = v[3 * k + 2];
}

void DemEngine::set_positions(std::span<const std::uint32_t> ids, std::span<const double> x) {
  if (halo_) throw Error("positions: cannot be set while the particles are shared among processes");
  const std::vector<std::size_t> at = owned_slots(ids, x.size(), "positions");
  // Every check before anything changes; the last position given to an id wins.
  std::map<std::uint32_t, std::pair<std::size_t, std::array<double, 3>>> to;  // id: its slot, where it goes
  for (std::size_t k = 0; k < ids.size(); ++k) {
    std::array<double, 3> c{x[3 * k], x[3 * k + 1], x[3 * k + 2]};
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(c[a]))
        throw Error("positions: particle " + std::to_string(ids[k]) + ": the position is not a finite number");
      const double lo = s_.domain.min[a], hi = s_.domain.max[a];
      if (s_.periodic[a]) {
        c[a] -= (hi - lo) * std::floor((c[a] - lo) / (hi - lo));
        if (!(c[a] < hi)) c[a] = lo;  // (rounding at the top)
      } else if (c[a] < lo || c[a] > hi) {
        throw Error("positions: particle " + std::to_string(ids[k]) + ": " + dem_detail::vec_text(x[3 * k], x[3 * k + 1], x[3 * k + 2]) +
                    " is outside the domain");
      }
    }
    to[ids[k]] = {at[k], c};
  }
  if (to.empty()) return;
  // Taken out and inserted at their new places: the paths of the flow, which drop the springs
  // and rebuild the list. (Nothing below can refuse them: they passed as particles before.)
  Particles moved;
  std::vector<std::uint32_t> gone;
  for (const auto& [id, where] : to) {
    const auto& [from, c] = where;
    moved.append(p_, from);
    const std::size_t m = moved.size() - 1;
    moved.x[m] = c[0], moved.y[m] = c[1], moved.z[m] = c[2];
    moved.fx[m] = moved.fy[m] = moved.fz[m] = moved.tx[m] = moved.ty[m] = moved.tz[m] = 0.0;
    gone.push_back(id);
  }
  remove_particles(gone);
  add_particles(moved);
}

}  // namespace cascade
