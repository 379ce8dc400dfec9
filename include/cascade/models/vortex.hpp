#pragma once
/// \file Seed 000's velocity-vortex model: particles (vortons) carry vorticity α = ω V; the
/// velocity at each vorton is the regularised Biot–Savart sum (Rosenhead–Moore core σ), taken,
/// as the thesis does, over the 27 cells around it of a grid fitted to the vortons' extent at
/// every evaluation — plus, unless switched off, a far field of cell-aggregated vortons (each
/// other cell as one vorton at its |α|-weighted centre, with its first-moment correction). Vortex stretching (α·∇)u, viscous
/// diffusion by particle strength exchange (Gaussian kernel, ε = σ), and buoyancy as a
/// vorticity source from each vorton's temperature; midpoint (RK2) time steps. The exact twin
/// is the direct O(N²) sum. See docs/models.md for the core-size conversion and the errors.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "cascade/models/fire.hpp"
#include "cascade/models/particle_set.hpp"

namespace cascade::models {

enum class VortexSum { kGrid, kGridFarField, kDirect };

struct VortexSettings {
  double dt = 0;
  Vec3 gravity{0, 0, 0};            ///< buoyancy acts against it
  ModelDomain domain;               ///< a vorton leaving it stops the run
  double core = 0;                  ///< σ of the Rosenhead–Moore kernel [m]
  double volume = 0;                ///< V of one vorton [m³] (PSE and ω = α / V)
  double viscosity = 0;             ///< ν [m²/s]; 0: inviscid
  bool stretching = true;
  VortexSum sum = VortexSum::kGridFarField;
  int grid_cells = 16;              ///< cells along the longest side of the fitted grid
  double ambient_temperature = 300;  ///< buoyancy g (T - T_a) / T_a
  double cooling = 0;               ///< dT/dt = -cooling (T - T_a) [1/s]
  bool allow_large_dt = false;
  /// Passive fire particles (emitters, cooling, ...) carried by the vortons' velocity, sampled
  /// every step on a grid of `velocity_cells` along the longest side of the box around vortons
  /// and fire. No emitters: none. Its dt is the vortex model's.
  FireSettings passive;
  int velocity_cells = 24;
};

/// The vortons: positions and velocities in `p` (velocities of the last evaluation), strengths
/// α (x, y, z) and temperatures.
struct Vortons {
  ParticleSet p;
  AlignedVector<double> ax, ay, az;  ///< α [m³/s]
  AlignedVector<double> temperature;
  void add(std::uint32_t id, const Vec3& x, const Vec3& alpha, double t);
  [[nodiscard]] std::size_t size() const { return p.size(); }
};

class VortexSystem {
 public:
  VortexSystem(VortexSettings settings, Vortons vortons);
  // The passive particles point at this object's velocity field: not copied, not moved.
  VortexSystem(const VortexSystem&) = delete;
  VortexSystem& operator=(const VortexSystem&) = delete;

  /// Where the solids (a World's spheres) are at the end of the coming step (call before
  /// step()). Each turns the flow round it as a sphere in potential flow does: a dipole
  /// (R³ / 2 r³) (U − 3 (U·r̂) r̂) with U the vortons' velocity at its centre less its own, set at
  /// the start of the step, added to what moves the vortons and the passive particles (not to
  /// the stretching); vortons and passive particles that still enter one are put back on its
  /// surface. Nothing acts back on the solids. Throws cascade::Error for a radius that is not
  /// positive or a pose that is not finite.
  void set_solids(std::span<const Solid> solids);
  [[nodiscard]] std::span<const Vec3> solid_forces() const { return solid_zero_; }
  [[nodiscard]] std::span<const Vec3> solid_torques() const { return solid_zero_; }
  /// The solids' dipoles' velocity at a point (0 without solids).
  [[nodiscard]] Vec3 solid_velocity_at(const Vec3& x) const;
  /// Between steps (a staged run): gravity (buoyancy) from the next step on.
  void set_gravity(const Vec3& g) {
    s_.gravity = g;
    if (passive_) passive_->set_gravity(g);
  }
  void step();

  [[nodiscard]] const Vortons& vortons() const { return v_; }
  [[nodiscard]] const ParticleSet& particles() const { return v_.p; }
  [[nodiscard]] const VortexSettings& settings() const { return s_; }
  [[nodiscard]] std::uint64_t step_count() const { return step_; }
  [[nodiscard]] double time() const { return time_; }
  /// min(σ / max |u|, V / max |α|): the time to cross a core and one turn of the strongest
  /// vorticity; dt may be up to kMaxRatio of it.
  [[nodiscard]] double critical_time_step() const;
  static constexpr double kMaxRatio = 0.5;
  /// Velocity induced at any point by all vortons, by the configured sum.
  [[nodiscard]] Vec3 velocity_at(const Vec3& x) const;
  /// The velocities of the vortons by a given sum, for the current positions (the error study).
  void velocities(VortexSum sum, std::vector<Vec3>& out) const;
  /// Cell edge of the last fitted grid [m].
  [[nodiscard]] double cell_edge() const { return cell_; }
  [[nodiscard]] double mass() const { return 1e-6; }  ///< nominal, for the energy probe
  [[nodiscard]] std::size_t memory_bytes() const;
  /// The passive fire particles, or null without emitters.
  [[nodiscard]] const FireSystem* passive() const { return passive_.get(); }
  /// The velocity grid they were last moved through.
  [[nodiscard]] const VelocityField& velocity_field() const { return field_; }

  /// Total circulation-weighted quantities: Σ α (conserved without stretching and viscosity).
  [[nodiscard]] Vec3 total_strength() const;

  struct State {
    Vortons vortons;
    std::uint64_t step = 0;
    double time = 0;
    FireSystem::State passive;  ///< empty without emitters
  };
  [[nodiscard]] State state() const;
  void restore(State state);

 private:
  // Rates at the current positions: velocity into du, dα/dt into da (per vorton, by slot).
  void rates(const double* x, const double* y, const double* z, const double* a0, const double* a1, const double* a2,
             const double* temp, std::vector<Vec3>& du, std::vector<Vec3>& da, VortexSum sum) const;
  void fit_grid(const double* x, const double* y, const double* z) const;

  VortexSettings s_;
  Vortons v_;
  std::uint64_t step_ = 0;
  double time_ = 0;
  // Per evaluation (mutable: velocity_at and velocities() fit their own grid).
  mutable UniformGrid grid_;
  mutable double cell_ = 0;
  struct CellSum {
    double x, y, z;     // |α|-weighted centre
    double a[3];        // Σ α
    double t_weight;    // Σ |α| (for the centre)
    double m[9];        // first moment M_ab = Σ α_a d_b, d = x_j - centre (the dipole term)
  };
  mutable std::vector<CellSum> cells_;            // by cell index (occupied ones used)
  mutable std::vector<std::uint32_t> occupied_;   // cell indices with vortons
  void sample_field();  // field_ from the vortons, around them and the passive particles

  std::vector<Vec3> u0_, a0_, u1_, a1_;
  Vortons mid_;
  std::unique_ptr<FireSystem> passive_;
  VelocityField field_;
  // Solids (vortex_solids.cpp): their poses, their dipoles' U of this step.
  std::vector<Solid> solids_;
  std::vector<Vec3> dipole_, solid_zero_;
  void set_dipoles();                                   // dipole_ from the vortons now
  void add_solid_velocity(const Vortons& at, std::vector<Vec3>& u) const;  // u[i] += dipoles at vorton i
  void keep_vortons_out();
};

}  // namespace cascade::models
