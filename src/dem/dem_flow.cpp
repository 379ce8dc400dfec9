// DemSystem: particles added and removed, walls and materials changed between steps (insertion,
// outlets, staged runs).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/dem/dem_system.hpp"
#include "dem_system_detail.hpp"

namespace cascade {

using dem_detail::check_material;

void DemSystem::add_particles(const Particles& added) {
  if (added.size() == 0) return;
  if (halo_) throw Error("particles are inserted on one process only (for now): start the scene without mpirun");
  // The springs by slot, then the new particles with empty rows; on any error the system is
  // restored as it was.
  keep_history();
  const std::size_t before = p_.size();
  const std::size_t rows_before = hist_.begin.size();
  const double max_radius_before = max_radius_, dt_critical_before = dt_critical_;
  try {
    for (std::size_t i = 0; i < added.size(); ++i) {
      p_.append(added, i);
      hist_.end_row();
    }
    n_own_ = n_total_ = p_.size();
    check_particles();
    for (std::size_t i = before; i < p_.size(); ++i) {
      max_radius_ = std::max(max_radius_, p_.radius[i]);
      dt_critical_ = std::min(dt_critical_, critical_step_of(i));
    }
    update_range();
    check_time_step();
    for (int a = 0; a < 3; ++a)
      if (s_.periodic[a] && 2.0 * (2.0 * max_radius_ + skin_) > s_.domain.max[a] - s_.domain.min[a])
        throw Error("domain: a periodic extent must be at least twice the largest diameter plus the skin");
  } catch (const Error&) {
    p_.truncate(before);
    hist_.begin.resize(rows_before);
    n_own_ = n_total_ = before;
    max_radius_ = max_radius_before, dt_critical_ = dt_critical_before;
    update_range();
    throw;
  }
  rebuild(true);
}

void DemSystem::remove_particles(std::span<const std::uint32_t> ids) {
  if (ids.empty()) return;
  if (halo_) throw Error("particles are removed on one process only (for now): start the scene without mpirun");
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
  if (to == n_own_) return;  // none of them here
  p_.truncate(to);
  hist_ = std::move(kept);
  n_own_ = n_total_ = to;
  rebuild(true);
}

void DemSystem::set_wall_active(std::size_t wall, bool active) {
  if (wall >= s_.walls.size()) throw Error("no plane wall " + std::to_string(wall));
  if ((wall_active_[wall] != 0) == active) return;
  keep_history();
  wall_active_[wall] = active ? 1 : 0;
  rebuild(true);  // the wall candidates without it (its springs are not carried) or with it
}

void DemSystem::set_material(std::size_t index, const Material& m) {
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

}  // namespace cascade
