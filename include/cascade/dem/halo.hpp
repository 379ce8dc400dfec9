#pragma once
/// \file What the DEM needs from a domain decomposition, without naming the transport: the
/// sub-domain this process owns, the exchange of particles (migration with their contact
/// history, ghost copies) at neighbour-list rebuilds, the ghost refresh of every step, and the
/// reductions. src/parallel implements it on MPI; the force code never sees MPI. docs/parallel.md.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

struct Particles;

/// The springs of the owned particles, one row per particle: the partner's key (a particle id,
/// or kWallTag | wall index) and the spring (3 doubles). Travels with a migrating particle.
struct CarriedHistory {
  std::vector<std::uint32_t> begin{0}, key;
  std::vector<double> xi;
  void clear() { begin.assign(1, 0), key.clear(), xi.clear(); }
  /// Adds a spring to the current row; `only_set`: springs that are zero (no contact) are left out.
  void keep(std::uint32_t partner, const double* spring, bool only_set = true) {
    // Bits, not values: a JKR contact held apart with a zero spring is stored as (−0, 0, 0).
    if (only_set && (std::bit_cast<std::uint64_t>(spring[0]) | std::bit_cast<std::uint64_t>(spring[1]) |
                     std::bit_cast<std::uint64_t>(spring[2])) == 0)
      return;
    key.push_back(partner);
    xi.insert(xi.end(), spring, spring + 3);
  }
  /// Ends the current row.
  void end_row() { begin.push_back(static_cast<std::uint32_t>(key.size())); }
};

/// How the domain is split: [parallel] ranks = [nx, ny, nz] (all 0: chosen by
/// MPI_Dims_create), and the particle-count imbalance (max / mean - 1) above which the
/// sub-domain boundaries are moved at the next rebuild.
struct DecompositionSettings {
  std::array<int, 3> ranks{0, 0, 0};
  double balance_threshold = 0.1;
};

class Halo {
 public:
  virtual ~Halo() = default;
  /// The sub-domain this process owns now (it moves when the load is balanced).
  [[nodiscard]] virtual Box owned_box() const = 0;
  /// Axes this process holds whole (one process along them): no ghosts come across them.
  [[nodiscard]] virtual std::array<bool, 3> spans() const = 0;
  /// Whether this process owns a particle at that position (wrapped on periodic axes).
  [[nodiscard]] virtual bool owns(double x, double y, double z) const = 0;
  /// At a rebuild: `p` holds the `n_owned` owned particles (rows of `history` alike). Owned
  /// particles that left the sub-domain go to their new owners with their rows, those that
  /// arrive are appended; then copies (ghosts, no rows) of every other process's particles
  /// within `width` of this sub-domain are appended after the owned ones. Positions stay
  /// wrapped: the receiver picks the periodic image it needs.
  virtual void exchange(Particles& p, std::size_t& n_owned, CarriedHistory& history, double width) = 0;
  /// The particles were reordered: the one at index from[s] is now at slot s.
  virtual void renumber(std::span<const std::uint32_t> from) = 0;
  /// Refreshes the ghosts' positions, velocities and spins from their owners (every step).
  virtual void refresh(Particles& p) = 0;

  // Reductions over all processes (every process calls them, in the same order).
  [[nodiscard]] virtual double max(double v) = 0;
  [[nodiscard]] virtual std::uint64_t min(std::uint64_t v) = 0;
  virtual void sum(std::span<double> v) = 0;
  /// Concatenation of every process's bytes, in process order, on the first process
  /// (empty elsewhere).
  [[nodiscard]] virtual std::vector<char> gather(std::span<const char> bytes) = 0;
  /// The same concatenation on every process.
  [[nodiscard]] virtual std::vector<char> all_gather(std::span<const char> bytes) = 0;
  /// Rows of `fields` doubles, each starting with a position: every row goes to each other
  /// process whose sub-domain is within `width` of that position (per axis, over the periodic
  /// images; collective). Returns the rows that came here, by sending process, each process's
  /// in its order (output that needs more than the ghost layer: the coarse-grained fields).
  [[nodiscard]] virtual std::vector<double> share_near(std::span<const double> rows, std::size_t fields, double width) = 0;
  [[nodiscard]] virtual bool root() const = 0;
};

}  // namespace cascade
