#pragma once
/// \file Particles that enter and leave during a run: [[insert]] (a region filled at a rate in
/// particles/s or kg/s, in batches, without overlap) and [[remove]] (an outlet region whose
/// particles are taken out and counted per material). Deterministic: a batch depends only on
/// the seed, its step and the particles there, never on threads; the counters are the whole
/// state (checkpoints carry them). docs/scene-format.md.

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/generators.hpp"

namespace cascade {

class Halo;

/// Where particles enter or leave: a box, or a cylinder; particles also enter in front of a
/// mesh face (inserts only).
struct FlowRegion {
  Box box;
  std::optional<Cylinder> cylinder;
  std::optional<SweptFace> face;
  [[nodiscard]] bool contains(const Vec3& x) const;
};

struct InsertDef {
  std::string name;          ///< stats.csv column NAME_inserted; messages
  FlowRegion region;
  int material = 0;
  RadiusDef radius;
  double rate = 0;           ///< particles per second, or
  double mass_rate = 0;      ///< kg per second (one of the two > 0), or
  int refill = -1;           ///< as many as the outlet with this index has taken (a constant fill)
  double start = 0;          ///< [s]
  double stop = std::numeric_limits<double>::infinity();
  std::uint64_t total = 0;   ///< at most this many particles in all; 0: no limit
  std::uint64_t every = 1;   ///< steps between batches
  Vec3 velocity{};
  double velocity_spread = 0;  ///< each component uniform in velocity ± spread
  std::uint64_t seed = 1;
};

struct RemoveDef {
  std::string name;          ///< stats.csv columns NAME_count, NAME_mass, NAME_mass_MATERIAL
  FlowRegion region;
  std::uint64_t every = 1;   ///< steps between looks
};

/// The counters of a flow: the next free id, what each insert placed (count, mass [kg]), what
/// each outlet took per material (count, mass [kg], index remove × materials + material).
struct FlowState {
  std::uint64_t next_id = 0;
  std::vector<std::uint64_t> inserted;
  std::vector<double> inserted_mass;
  std::vector<std::uint64_t> removed;
  std::vector<double> removed_mass;
};

/// What one step boundary changes: the ids to remove, then the particles to add — those of
/// this process; and how many leave and come in on all processes together (with several, every
/// process must apply a change that is not empty somewhere: it rebuilds their lists together).
struct FlowChanges {
  std::vector<std::uint32_t> removed;
  Particles added;
  std::size_t removed_anywhere = 0, added_anywhere = 0;
  [[nodiscard]] bool empty() const { return removed_anywhere == 0 && added_anywhere == 0; }
};

class ParticleFlow {
 public:
  ParticleFlow() = default;
  /// `first_id`: the id of the first inserted particle (then +1 each); `walls`: the planes no
  /// inserted particle may cross. cascade::Error naming the insert or outlet for a bad one.
  ParticleFlow(std::vector<InsertDef> inserts, std::vector<RemoveDef> removes, std::vector<Material> materials,
               std::vector<Wall> walls, double dt, std::uint64_t first_id);

  [[nodiscard]] bool empty() const { return inserts_.empty() && removes_.empty(); }
  /// Whether something is due at the boundary after `step` steps.
  [[nodiscard]] bool due(std::uint64_t step) const;
  /// The first step after `step` at which something is due (UINT64_MAX: never).
  [[nodiscard]] std::uint64_t next_due(std::uint64_t step) const;
  /// The changes due at the boundary after `step` steps (time `time`), given the particles now
  /// (the first `owned` are this process's) and which plane walls are in (`plane_active`, one
  /// per wall; empty: all); the counters advance as if they were applied (apply them: remove,
  /// then add). With a `halo`, collective: every process calls it at the same boundaries and
  /// gets the same counters, its own removals and the new particles it owns.
  [[nodiscard]] FlowChanges changes(const Particles& now, std::uint64_t step, double time,
                                    std::span<const std::uint8_t> plane_active = {},
                                    std::size_t owned = std::numeric_limits<std::size_t>::max(), Halo* halo = nullptr);

  [[nodiscard]] const FlowState& state() const { return state_; }
  /// cascade::Error if the counters do not fit these inserts, outlets and materials.
  void restore(FlowState state);

  /// stats.csv columns and their values (NAME_inserted per insert; NAME_count, NAME_mass and,
  /// with several materials, NAME_mass_MATERIAL per outlet).
  [[nodiscard]] std::vector<std::string> columns() const;
  void values(std::vector<double>& out) const;

 private:
  std::vector<InsertDef> inserts_;
  std::vector<RemoveDef> removes_;
  std::vector<Material> materials_;
  std::vector<Wall> walls_;
  std::vector<double> mean_mass_;  // per insert: the mean particle mass of its distribution
  double dt_ = 0;
  FlowState state_;
};

}  // namespace cascade
