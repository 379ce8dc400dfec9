#pragma once
/// \file Where SphSystem::advance() runs its steps' bodies (models/sph_bodies.hpp) when not in the
/// CPU's own loops: a device (src/gpu/cuda/device_sph.cu) holding its own copy of the arrays. As
/// the spring-mass model's SpringMassBackend: the system uploads at the start of each call,
/// downloads before an error and at the return, and keeps every decision; the sort into grid
/// order, the Verlet rows and the wall rows are rebuilt on the backend itself (rebuild()), so the
/// particles stay there between the call's first and last step. The weakly compressible solver,
/// without solids.

#include <cstddef>
#include <cstdint>
#include <utility>

#include "cascade/grid/grid_bodies.hpp"
#include "cascade/models/sph_bodies.hpp"

namespace cascade::models {

/// Every array of a view a backend holds its own copy of, for two views at once (host, backend):
/// f(host_pointer, backend_pointer&, count, changes), `changes` for what the steps write.
template <class F>
void for_each_array(const SphView& host, SphView& dev, F&& f) {
  const std::size_t n = host.n, nb = host.nb;
  const ParticleArrays& h = host.p;
  ParticleArrays& d = dev.p;
  for (auto [from, to] : {std::pair{h.x, &d.x}, {h.y, &d.y}, {h.z, &d.z}, {h.vx, &d.vx}, {h.vy, &d.vy}, {h.vz, &d.vz},
                          {h.ax, &d.ax}, {h.ay, &d.ay}, {h.az, &d.az}, {host.rho, &dev.rho}, {host.pressure, &dev.pressure},
                          {host.p_over_rho2, &dev.p_over_rho2}})
    f(from, *to, n, true);
  for (auto [from, to] : {std::pair{host.b_pressure, &dev.b_pressure}, {host.b_rho, &dev.b_rho},
                          {host.b_p_over_rho2, &dev.b_p_over_rho2}})
    f(from, *to, nb, true);
  f(host.id, dev.id, n, false);
  f(host.row_begin, dev.row_begin, n + 1, false), f(host.partner, dev.partner, host.entries, false);
  f(host.x0, dev.x0, n, false), f(host.y0, dev.y0, n, false), f(host.z0, dev.z0, n, false);
  f(host.bx, dev.bx, nb, false), f(host.by, dev.by, nb, false), f(host.bz, dev.bz, nb, false);
  f(host.b_first, dev.b_first, host.b_cells, false), f(host.b_last, dev.b_last, host.b_cells, false);
  f(host.fb_begin, dev.fb_begin, n + 1, false), f(host.fb_index, dev.fb_index, host.wall_entries, false);
  f(host.bf_begin, dev.bf_begin, nb + 1, false), f(host.bf_index, dev.bf_index, host.wall_entries, false);
}

class SphBackend {
 public:
  virtual ~SphBackend() = default;
  [[nodiscard]] virtual const char* name() const = 0;
  /// Copies the whole view to the backend's arrays.
  virtual void upload(const SphView& view) = 0;
  /// Copies what the steps change (particles, densities, pressures) back into the view's arrays.
  virtual void download(const SphView& view) = 0;
  /// kick_drift_particle on every particle, then its move since the list: the first slot that
  /// went wrong (n: none) and the largest squared move (NaN left out).
  struct KickResult {
    std::size_t wrong;
    double max_move2;
  };
  virtual KickResult kick(const KickDriftConstants& k) = 0;
  /// sph_density on every fluid particle, sph_wall_pressure on every boundary particle, then
  /// sph_acceleration, under gravity g (the ramp's value at this step).
  virtual void forces(const double g[3]) = 0;
  /// What the host's rebuild does, done here on the particles as they are here: every particle
  /// array and the ids sorted into the grid's order, the full Verlet rows within `reach` and their
  /// reference positions, then the wall rows and their transpose. False where the backend cannot:
  /// the system then downloads and rebuilds on the host.
  virtual bool rebuild(const gpu::GridLayout& layout, double reach) = 0;
  /// After rebuild(): the slots' ids and the positions the list was built on (the host rebuilds
  /// the same lists from them).
  virtual void download_order(std::uint32_t* id, double* x0, double* y0, double* z0) = 0;
};

}  // namespace cascade::models
