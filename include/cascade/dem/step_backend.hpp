#pragma once
/// \file Where a sphere DEM runs its steps' bodies (dem/dem_bodies.hpp) when not in the CPU's own
/// loops: a device (src/gpu/cuda/device_dem.cu) that holds its own copy of the arrays. The system
/// keeps the control: it uploads at the start of each advance(), asks for the kicks, the forces and
/// the neighbour-list rebuilds (on the backend: dem/dem_list_bodies.hpp; on the host where it
/// cannot), and downloads before an error and at the return; between them the particles stay on
/// the device. The
/// results are the CPU step's, bit for bit, where the device rounds as the host does
/// (docs/gpu.md).

#include <cstddef>
#include <utility>

#include "cascade/dem/dem_bodies.hpp"
#include "cascade/dem/dem_list_bodies.hpp"
#include "cascade/grid/grid_bodies.hpp"

namespace cascade {

namespace dem {

/// Every array of a view that a backend holds its own copy of, in a fixed order, for two views
/// at once (the host's and the backend's): f(host_pointer, backend_pointer&, count, changes) with
/// `changes` true for what the steps write (downloaded back). entry, entry_dissipated and
/// dissipated are the backend's scratch, not visited.
template <class F>
void for_each_array(const StepView& host, StepView& dev, F&& f) {
  const std::size_t n = host.n, e = host.entries;
  const ParticleState& h = host.p;
  ParticleState& d = dev.p;
  for (auto [from, to] : {std::pair{h.x, &d.x}, {h.y, &d.y}, {h.z, &d.z}, {h.vx, &d.vx}, {h.vy, &d.vy}, {h.vz, &d.vz},
                          {h.wx, &d.wx}, {h.wy, &d.wy}, {h.wz, &d.wz}, {h.fx, &d.fx}, {h.fy, &d.fy}, {h.fz, &d.fz},
                          {h.tx, &d.tx}, {h.ty, &d.ty}, {h.tz, &d.tz}})
    f(from, *to, n, true);
  f(h.radius, d.radius, n, false), f(h.inv_mass, d.inv_mass, n, false), f(h.inv_inertia, d.inv_inertia, n, false);
  f(h.material, d.material, n, false);
  f(h.x0, d.x0, n, false), f(h.y0, d.y0, n, false), f(h.z0, d.z0, n, false);
  f(host.row_begin, dev.row_begin, n + 1, false), f(host.partner, dev.partner, e, false);
  f(host.owner, dev.owner, e, false);
  f(host.rev_begin, dev.rev_begin, n + 1, false), f(host.rev, dev.rev, host.rev_begin[n], false);
  f(host.spring, dev.spring, 3 * e, true);
  const std::size_t candidates = host.wall_begin[n];
  f(host.wall_begin, dev.wall_begin, n + 1, false), f(host.wall, dev.wall, candidates, false);
  f(host.wall_spring, dev.wall_spring, 3 * candidates, true);
  f(host.walls, dev.walls, host.wall_count, false);
  f(host.id, dev.id, n, false), f(host.wall_active, dev.wall_active, host.wall_count, false);
  f(host.coefficients, dev.coefficients, static_cast<std::size_t>(host.columns) * host.columns, false);
}

}  // namespace dem

class StepBackend {
 public:
  virtual ~StepBackend() = default;
  /// A short name for messages and reports ("cuda: NVIDIA H100 ...").
  [[nodiscard]] virtual const char* name() const = 0;
  /// Copies the whole view to the backend's arrays: the particles, the list and its springs,
  /// the wall candidates, the walls and the law (the view's host pointers stay valid until the
  /// next upload).
  virtual void upload(const dem::StepView& view) = 0;
  /// Copies what the steps change back into the view's arrays: the particles' positions,
  /// velocities, spins, forces and torques, the springs and the wall springs.
  virtual void download(const dem::StepView& view) = 0;
  /// What one kick pass found: the first slot that blew up and the first that left the domain
  /// (n: none), the largest squared move since the list was built.
  struct KickResult {
    std::size_t blown, outside;
    double max_move2;
  };
  /// kick_particle<kSecondHalf, kFirstHalf, wrap> on every particle (at least one half).
  virtual KickResult kick(bool second_half, bool first_half, bool wrap, const dem::KickConstants& k) = 0;
  /// pair_entry on every entry, then particle_sums on every particle; with `ledger` their
  /// energy ledger too (each particle's dissipation: its walls', then its row's entries').
  virtual void forces(bool ledger) = 0;
  /// After forces(true): every particle's dissipation of that evaluation, into `dissipated` (n).
  virtual void download_dissipated(double* dissipated) = 0;

  /// Whether rebuild() can run here (else the system downloads and rebuilds on the host).
  [[nodiscard]] virtual bool can_rebuild() const = 0;
  /// The bounding box of the particles' finite coordinates (bounding_box of uniform_grid.hpp: 0
  /// and 1 on an axis with none), for the list's grid.
  virtual void bounds(double lo[3], double hi[3]) = 0;
  /// DemEngine::rebuild(carry) for one process and the uniform grid, on the backend's own arrays
  /// (dem/dem_list_bodies.hpp): the set springs kept by key, every particle array and the ids
  /// sorted into `layout`'s grid order, the half list (pairs within r_i + r_j + skin) with its
  /// reverse, the springs carried, the wall candidates within r + skin with theirs, the list's
  /// positions. `cutoff2`: the cell edge squared.
  virtual void rebuild(const gpu::GridLayout& layout, double cutoff2, double skin) = 0;
  /// After rebuild(): the list's entries and wall candidates (to size the host's arrays).
  struct ListSizes {
    std::uint32_t entries, candidates;
  };
  [[nodiscard]] virtual ListSizes list_sizes() = 0;
  /// After rebuild(): every array of the view, the ones the steps do not change too (the order,
  /// the list, the particles' radii, masses, materials and ids), into the view's arrays.
  virtual void download_list(const dem::StepView& view) = 0;
};

}  // namespace cascade
