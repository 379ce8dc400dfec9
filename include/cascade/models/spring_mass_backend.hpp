#pragma once
/// \file Where SpringMassSystem::advance() runs its steps' bodies (models/spring_mass_bodies.hpp)
/// when not in the CPU's own loops: a device (src/gpu/cuda/device_spring_mass.cu) holding its own
/// copy of the arrays. As the sphere DEM's StepBackend (dem/step_backend.hpp): the system uploads
/// at the start of each call, downloads before an error and at the return, and keeps every
/// decision; the sort into grid order and the Verlet list are rebuilt on the backend itself
/// (rebuild()), so that the particles stay there between the call's first and last step.

#include <cstddef>
#include <type_traits>
#include <utility>

#include "cascade/grid/grid_bodies.hpp"
#include "cascade/models/spring_mass_bodies.hpp"

namespace cascade::models {

/// Every array of a view a backend holds its own copy of, for two views at once (host, backend):
/// f(host_pointer, backend_pointer&, count, changes), `changes` for what the steps write.
template <class F>
void for_each_array(const SpringMassView& host, SpringMassView& dev, F&& f) {
  const std::size_t n = host.n;
  const ParticleArrays& h = host.p;
  ParticleArrays& d = dev.p;
  for (auto [from, to] : {std::pair{h.x, &d.x}, {h.y, &d.y}, {h.z, &d.z}, {h.vx, &d.vx}, {h.vy, &d.vy}, {h.vz, &d.vz},
                          {h.ax, &d.ax}, {h.ay, &d.ay}, {h.az, &d.az}})
    f(from, *to, n, true);
  f(host.id, dev.id, n, false);
  f(host.row_begin, dev.row_begin, n + 1, false), f(host.partner, dev.partner, host.entries, false);
  f(host.x0, dev.x0, n, false), f(host.y0, dev.y0, n, false), f(host.z0, dev.z0, n, false);
  f(host.walls, dev.walls, host.wall_count, false);
  f(host.slot_of_id, dev.slot_of_id, n, false), f(host.bond_begin, dev.bond_begin, n + 1, false);
  f(host.bond_partner, dev.bond_partner, host.bond_begin[n], false), f(host.bond_rest, dev.bond_rest, host.bond_begin[n], false);
}

class SpringMassBackend {
 public:
  virtual ~SpringMassBackend() = default;
  [[nodiscard]] virtual const char* name() const = 0;
  /// Copies the whole view to the backend's arrays.
  virtual void upload(const SpringMassView& view) = 0;
  /// Copies the particles' positions, velocities and accelerations back into the view's arrays.
  virtual void download(const SpringMassView& view) = 0;
  /// kick_drift_particle on every particle, then its move since the list: the first slot that
  /// went wrong (n: none) and the largest squared move (NaN left out).
  struct KickResult {
    std::size_t wrong;
    double max_move2;
  };
  virtual KickResult kick(const KickDriftConstants& k) = 0;
  /// spring_mass_own, then spring_mass_contacts, on every particle.
  virtual void forces() = 0;
  /// What SortedNeighbors::rebuild does on the host, done here on the particles as they are
  /// here: every particle array and the ids sorted into the grid's order (grid/grid_bodies.hpp's
  /// keys, a stable sort, a gather), the full Verlet rows within `reach` (the CPU's rows, in
  /// their order), their reference positions, slot_of_id. False where the backend cannot: the
  /// system then downloads and rebuilds on the host.
  virtual bool rebuild(const gpu::GridLayout& layout, double reach) = 0;
  /// After rebuild(): the slots' ids and the positions the list was built on, for the host to
  /// take the same order and list (with download()'s particles).
  virtual void download_order(std::uint32_t* id, double* x0, double* y0, double* z0) = 0;
};

}  // namespace cascade::models
