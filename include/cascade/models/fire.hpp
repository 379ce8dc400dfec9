#pragma once
/// \file Seed 000's non-interacting fire: particles born at emitters (point, disc, box, triangle
/// surface) with a rate, a lifetime and a temperature; they rise by buoyancy, cool towards the
/// ambient temperature, relax towards the air's velocity (wind plus divergence-free curl-noise
/// turbulence) and die at the end of their life. No particle sees another — the baseline the
/// thesis compares the vortex model against. Updated by exact exponentials over a step (stable
/// for any dt). The particles are kept in grid order for locality. See docs/models.md.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cascade/core/random.hpp"
#include "cascade/models/fire_backend.hpp"
#include "cascade/models/fire_bodies.hpp"
#include "cascade/models/particle_set.hpp"

namespace cascade::models {

enum class EmitterKind { kPoint, kDisc, kBox, kSurface };

/// Air velocity on the nodes of a regular grid, sampled trilinearly (zero outside): how the
/// vortex model moves its passive fire particles.
struct VelocityField {
  Vec3 origin{0, 0, 0};
  double spacing = 1;
  std::array<std::size_t, 3> nodes{0, 0, 0};
  std::vector<Vec3> u;  ///< node (i, j, k) at i + nodes[0] (j + nodes[1] k)
  [[nodiscard]] Vec3 sample(const Vec3& x) const;
};

struct Emitter {
  EmitterKind kind = EmitterKind::kPoint;
  Vec3 position{0, 0, 0};  ///< point; disc centre
  Vec3 normal{0, 0, 1};    ///< disc
  double radius = 0;       ///< disc
  Box box;                 ///< box
  std::vector<std::array<Vec3, 3>> triangles;  ///< surface (a mesh's triangles, world frame)
  double rate = 0;          ///< particles per second
  double lifetime = 1;      ///< [s]
  double temperature = 1000;  ///< at birth [K]
  Vec3 velocity{0, 0, 0};   ///< at birth [m/s]
  double velocity_spread = 0;  ///< uniform random in a ball of this radius, added [m/s]
  double stop = 1e300;         ///< no births from this time on [s] (a puff)
  std::string label;        ///< for messages
};

struct FireSettings {
  double dt = 0;
  Vec3 gravity{0, 0, -9.81};       ///< buoyancy acts against it
  ModelDomain domain;              ///< particles that leave it are removed (smoke leaves the scene)
  double ambient_temperature = 300;  ///< T_a [K]
  double cooling = 1;              ///< rate k of dT/dt = -k (T - T_a) [1/s]
  double drag_time = 0.1;          ///< τ of dv/dt = (u_air - v) / τ [s]
  Vec3 wind{0, 0, 0};              ///< [m/s]
  double turbulence = 0;           ///< r.m.s. speed of the curl-noise air motion [m/s]
  double turbulence_scale = 0.1;   ///< its wavelength [m]
  double particle_mass = 1e-6;     ///< nominal, for energies [kg]
  double cell_size = 0.05;         ///< grid cell for the sort into grid order [m]
  std::uint64_t seed = 1;
  std::vector<Emitter> emitters;
};

struct FireStats {
  Energies energy;
  std::size_t alive = 0;
  std::uint64_t emitted = 0;
  double mean_temperature = 0, max_temperature = 0;
};

class FireSystem {
 public:
  FireSystem(FireSettings settings);

  /// Where the solids (a World's spheres) are at the end of the coming step (call before
  /// step()): a fire particle that moves into one is put back on its surface, its velocity into
  /// the ball (relative to the ball's surface) taken away — smoke flows round a stone. Fire
  /// particles are massless effects: the solids feel nothing. Throws cascade::Error for a
  /// radius that is not positive or a pose that is not finite.
  void set_solids(std::span<const Solid> solids);
  void step();
  /// `steps` calls of step(), on the step backend where one is set.
  void advance(std::uint64_t steps);
  /// Runs advance()'s steps on `backend` (a GPU: docs/gpu.md; nullptr: the CPU's loops again):
  /// the particles go to it at the start of each call and come back at its end; their moves,
  /// deaths and the sorts into grid order run there, the births (the emitters' random streams)
  /// on the host, appended there. step() stays on the CPU. cascade::Error with solids or an air
  /// field (a World's, the vortex model's: their passes are the CPU's).
  void set_step_backend(std::shared_ptr<FireBackend> backend);
  [[nodiscard]] const FireBackend* step_backend() const { return backend_.get(); }
  /// The arrays and this step's constants as the per-element bodies see them (fire_bodies.hpp).
  [[nodiscard]] FireView view();
  /// Zero: fire particles push nothing (the same calls as the fluids' for a World).
  [[nodiscard]] std::span<const Vec3> solid_forces() const { return solid_zero_; }
  [[nodiscard]] std::span<const Vec3> solid_torques() const { return solid_zero_; }
  void set_gravity(const Vec3& g) { s_.gravity = g; }

  [[nodiscard]] const ParticleSet& particles() const { return p_; }
  [[nodiscard]] std::span<const double> temperature() const { return temperature_; }
  [[nodiscard]] std::span<const double> age() const { return age_; }
  [[nodiscard]] const FireSettings& settings() const { return s_; }
  [[nodiscard]] double mass() const { return s_.particle_mass; }
  [[nodiscard]] std::uint64_t step_count() const { return step_; }
  [[nodiscard]] double time() const { return time_; }
  /// min(τ, 1/k): the exponential update is stable for any dt, but the motion is resolved only
  /// with dt well below it.
  [[nodiscard]] double critical_time_step() const;
  [[nodiscard]] FireStats stats() const;
  [[nodiscard]] std::size_t memory_bytes() const;
  /// The air's velocity at a point: wind plus curl noise (divergence-free), plus the field set
  /// by set_air_field.
  [[nodiscard]] Vec3 air_velocity(const Vec3& x) const;
  /// An air motion to add (the vortex model's velocity grid); null: none. Not owned.
  void set_air_field(const VelocityField* field) { field_ = field; }

  /// Everything the next steps depend on, random generators included.
  struct State {
    ParticleSet particles;
    AlignedVector<double> temperature, age, lifetime;
    std::vector<double> owed;  ///< per emitter: the fraction of a particle not yet emitted
    std::vector<std::uint64_t> random;  ///< per emitter: generator state
    std::uint64_t step = 0, emitted = 0;
    double time = 0;
  };
  [[nodiscard]] State state() const;
  void restore(State state);

 private:
  // The arrays births are appended to: the system's own, or a backend's staging.
  struct Births {
    ParticleSet& p;
    AlignedVector<double>&temperature, &age, &lifetime;
  };
  void emit(std::size_t e, std::size_t count, Births to);
  void emit_all(Births to);  // this step's births of every emitter
  Vec3 sample(std::size_t e);
  [[nodiscard]] FireView air_view() const;  // the air's part of view()
  [[nodiscard]] GridSpec sort_spec() const;

  FireSettings s_;
  ParticleSet p_;
  AlignedVector<double> temperature_, age_, lifetime_;
  std::vector<double> owed_, area_sum_;  // area_sum_: per surface emitter, cumulative areas (flattened)
  std::vector<std::size_t> area_first_;
  std::vector<Random> random_;
  std::vector<FireMode> modes_;  // wave vector, the velocity amplitude A (k × e), the phase
  std::uint64_t step_ = 0, emitted_ = 0;
  double time_ = 0;
  UniformGrid grid_;
  GridSorter sorter_;
  const VelocityField* field_ = nullptr;
  FieldView field_view_{};  // field_ as the bodies read it (air_view)
  std::shared_ptr<FireBackend> backend_;
  ParticleSet born_;  // a backend's staging of a step's births
  AlignedVector<double> born_temperature_, born_age_, born_lifetime_;
  std::vector<Solid> solids_;
  std::vector<Vec3> solid_zero_;
  UniformGrid solids_grid_;  // over the solids' centres, every step
  AlignedVector<double> solid_x_[3];
  void keep_out_of_solids();  // fire_solids.cpp
};

}  // namespace cascade::models
