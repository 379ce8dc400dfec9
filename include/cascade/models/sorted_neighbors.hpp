#pragma once
/// \file What every interacting model does to find its neighbours: keep the particles sorted in
/// grid order (seed 000) and a Verlet list of partners within cutoff + skin, both renewed only
/// when a particle has moved half the skin since the last build. Between builds the slots stay
/// fixed; the list fixes the order of every force sum, which is why checkpoints carry the
/// positions of the last build (restore() rebuilds the same list from them).

#include <cstdint>
#include <initializer_list>
#include <span>

#include "cascade/grid/uniform_grid.hpp"
#include "cascade/grid/verlet_list.hpp"
#include "cascade/models/particle_set.hpp"

namespace cascade::models {

class SortedNeighbors {
 public:
  /// Partners within `cutoff` are wanted; `skin` > 0 is the list's margin.
  void configure(double cutoff, double skin, const ModelDomain& domain);

  /// Rebuilds when needed (first call, or a particle moved more than skin / 2): sorts p (and the
  /// `extra` per-particle arrays) into grid order, then lists the partners. True if it did.
  bool update(ParticleSet& p, std::initializer_list<AlignedVector<double>*> extra = {});
  /// update()'s rebuild, unconditionally (a step backend tested the move itself).
  void rebuild(ParticleSet& p, std::initializer_list<AlignedVector<double>*> extra = {});
  /// The list a step backend built `builds` times since the host's last (its particles already in
  /// its grid order, which they keep): the grid and the list from the positions of its last build
  /// (x0, y0, z0 by slot). Throws cascade::Error if those are not in grid order (an internal error).
  void adopt(std::span<const double> x0, std::span<const double> y0, std::span<const double> z0, std::uint64_t builds);

  /// The model's state: its particles, step and time, and the positions of the last build.
  [[nodiscard]] ModelState state(const ParticleSet& p, std::uint64_t step, double time) const;
  /// The inverse: checks the particle count, rebuilds the list of the build `state` was saved
  /// after (without moving any particle; cascade::Error if its positions are not in grid order)
  /// and moves the particles, step and time into the model's.
  void restore(ModelState& state, ParticleSet& p, std::uint64_t& step, double& time);

  [[nodiscard]] const VerletList& list() const { return list_; }
  [[nodiscard]] const UniformGrid& grid() const { return grid_; }
  [[nodiscard]] double cutoff() const { return cutoff_; }
  [[nodiscard]] double skin() const { return skin_; }
  /// Domain extent on periodic axes, 0 elsewhere (minimum image: d -= period · round(d / period)).
  [[nodiscard]] const double* period() const { return period_; }
  [[nodiscard]] std::uint64_t rebuilds() const { return rebuilds_; }
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  GridSpec spec_;
  GridSorter sorter_;
  UniformGrid grid_;
  VerletList list_;
  double cutoff_ = 0, skin_ = 0, period_[3]{};
  std::uint64_t rebuilds_ = 0;
  bool built_ = false;
};

}  // namespace cascade::models
