#pragma once
/// \file Weakly compressible SPH water (seed 000's SPH model): summation density with the
/// Wendland C2 kernel, Tait equation of state, Monaghan's artificial viscosity, and walls made
/// of fixed boundary particles whose pressure is extrapolated from the fluid (Adami, Hu & Adams
/// 2012). The grid cell is the kernel support (cell_size::sph). See docs/models.md.

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "cascade/core/simd_targets.hpp"
#include "cascade/models/particle_set.hpp"
#include "cascade/models/sorted_neighbors.hpp"
#include "cascade/models/sph_backend.hpp"

namespace cascade::models {

/// The Wendland C2 kernel in 3-D with support radius h (zero for r >= h).
struct WendlandC2 {
  double h = 1, sigma = 1;  // sigma = 21 / (2 pi h^3)
  explicit WendlandC2(double support);
  [[nodiscard]] double w(double r) const {
    const double q = r / h, t = 1.0 - q;
    return q < 1.0 ? sigma * t * t * t * t * (1.0 + 4.0 * q) : 0.0;
  }
  /// dW/dr / r (the gradient is this times the separation vector); finite at r = 0.
  [[nodiscard]] double dw_over_r(double r) const {
    const double q = r / h, t = 1.0 - q;
    return q < 1.0 ? -20.0 * sigma * t * t * t / (h * h) : 0.0;
  }
};

struct SphSettings {
  double dt = 0;
  Vec3 gravity{0, 0, 0};
  ModelDomain domain;
  double spacing = 0;          ///< initial particle spacing dx [m]
  double rest_density = 1000;  ///< ρ0 [kg/m³]
  double kernel_width = 0;     ///< support radius [m]; 0: 3 dx
  double sound_speed = 0;      ///< numerical speed of sound [m/s]; 0: 10 · sqrt(2 |g| H), H the fluid's height
  double viscosity = 0.02;     ///< Monaghan's α
  std::vector<Wall> walls;    ///< each sampled by boundary particles behind it
  /// Gravity rises smoothly from 0 to its full value over this time [s] (Adami et al. 2012):
  /// water then settles into hydrostatic equilibrium without ringing. 0: full from the start.
  double gravity_ramp = 0;
  /// Weakly compressible (Tait, explicit) or implicit incompressible SPH (IISPH, Ihmsen et al.
  /// 2014): a pressure Poisson equation solved every step by relaxed Jacobi until the mean
  /// predicted density error is below `density_tolerance`; dt limited by the flow, not sound.
  enum class Solver { kWeaklyCompressible, kIisph };
  Solver solver = Solver::kWeaklyCompressible;
  double density_tolerance = 1e-3;  ///< IISPH: mean |ρ/ρ0 - 1| to reach
  double max_density_tolerance = 1e-2;  ///< IISPH: and the largest, on every compressed particle
  int max_iterations = 100;         ///< IISPH
  /// IISPH: Jacobi relaxation. 0.5 (the paper's) diverges with this kernel's 113 neighbours;
  /// 0.2-0.3 converge (measured, docs/models.md).
  double relaxation = 0.25;
  bool allow_large_dt = false;
};

struct SphStats {
  Energies energy;
  double max_density_error = 0;   ///< max |ρ/ρ0 - 1|
  double mean_density_error = 0;  ///< mean |ρ/ρ0 - 1|
  /// max(ρ/ρ0 - 1, 0), largest and mean: the compression alone (the free surface's kernel
  /// deficit, tens of %, is in the errors above but is not compression).
  double max_compression = 0;
  double mean_compression = 0;
  double max_speed = 0;
};

class SphSystem {
 public:
  /// Validates the settings (throws cascade::Error), samples the walls and evaluates the first
  /// densities and accelerations.
  SphSystem(SphSettings settings, ParticleSet fluid, std::span<const Solid> solids = {});

  /// Where the solids are at the end of the coming step (call before step()). The fluid sees a
  /// solid as boundary particles that move with it — the lattice points nearest its centre, as
  /// many as fill its volume, one kernel width deep — whose pressure is extrapolated from the
  /// fluid as for the walls (Adami et al. 2012, with its acceleration), and it feels their
  /// reaction. A change of number or radii samples them anew. Throws cascade::Error for a radius
  /// below 1.5 spacings (the fluid must resolve it) or a pose that is not finite.
  void set_solids(std::span<const Solid> solids);
  void step();
  /// `steps` calls of step(), on the step backend where one is set.
  void advance(std::uint64_t steps);
  /// Runs advance()'s steps on `backend` (a GPU: docs/gpu.md; nullptr: the CPU's loops again),
  /// with the CPU's bits where it rounds as the host does; the particles go to it at the start
  /// of each call and come back at its end (the sort and both lists rebuilt there, the host
  /// rebuilding the same lists from its order then). step() stays on the CPU. cascade::Error for
  /// the IISPH solver and with solids (their passes are the CPU's).
  void set_step_backend(std::shared_ptr<SphBackend> backend);
  [[nodiscard]] const SphBackend* step_backend() const { return backend_.get(); }
  /// The arrays as the per-element bodies see them (sph_bodies.hpp), weakly compressible solver.
  [[nodiscard]] SphView view();
  /// The fluid's force and torque (about the centre) on each solid, from the last evaluation.
  [[nodiscard]] std::span<const Vec3> solid_forces() const { return solid_force_; }
  [[nodiscard]] std::span<const Vec3> solid_torques() const { return solid_torque_; }
  /// Boundary particles of the solids (positions and velocities of the last evaluation).
  [[nodiscard]] const ParticleSet& solid_samples() const { return sb_; }

  [[nodiscard]] const ParticleSet& particles() const { return p_; }
  [[nodiscard]] const SphSettings& settings() const { return s_; }
  /// Between steps (a staged run): gravity from the next step on (the sound speed stays).
  void set_gravity(const Vec3& g) { s_.gravity = g; }
  /// Gravity now: the settings', raised smoothly over gravity_ramp from the start.
  [[nodiscard]] Vec3 gravity_now() const;
  [[nodiscard]] std::span<const double> density() const { return rho_; }
  [[nodiscard]] std::span<const double> pressure() const { return pressure_; }
  /// Boundary particles (fixed) and their extrapolated pressures.
  [[nodiscard]] const ParticleSet& boundary() const { return b_; }
  [[nodiscard]] std::span<const double> boundary_pressure() const { return b_pressure_; }
  [[nodiscard]] double mass() const { return mass_; }
  [[nodiscard]] double sound_speed() const { return c_; }
  [[nodiscard]] double kernel_width() const { return kernel_.h; }
  [[nodiscard]] std::uint64_t step_count() const { return step_; }
  /// Builds of the sort and the lists so far.
  [[nodiscard]] std::uint64_t rebuilds() const { return neighbors_.rebuilds(); }
  [[nodiscard]] double time() const { return time_; }
  /// h / c with h = kernel_width / 2 (the smoothing length) for the weakly compressible solver,
  /// h / (c / 10) — the fastest flow the sound speed was chosen for — for IISPH; dt may be up
  /// to kMaxCourant of it.
  [[nodiscard]] double critical_time_step() const {
    return 0.5 * kernel_.h / (s_.solver == SphSettings::Solver::kIisph ? 0.1 * c_ : c_);
  }
  /// IISPH: Jacobi iterations of the last step, and their final mean predicted density error.
  [[nodiscard]] int last_iterations() const { return iterations_; }
  [[nodiscard]] double last_solver_error() const { return solver_error_; }
  [[nodiscard]] double last_solver_max_error() const { return solver_max_error_; }
  static constexpr double kMaxCourant = 0.4;
  [[nodiscard]] SphStats stats() const;
  /// The fluid's pressure at a point, as SPH represents the field: the Shepard-normalised
  /// kernel average Σ p_j W / Σ W over the fluid particles within the kernel width (what a
  /// pressure gauge in an SPH code reads; single particles carry the scheme's pressure noise).
  /// NaN where no fluid particle is within reach.
  [[nodiscard]] double pressure_at(const Vec3& point) const;
  [[nodiscard]] std::size_t memory_bytes() const;

  using State = ModelState;
  [[nodiscard]] State state() const;
  void restore(State state);

 private:
  void sample_walls();
  void evaluate();  // sort and lists when needed, then forces() for the active SIMD target
  // The loops over partners, once per SIMD target (src/models/sph_kernels.inl): densities,
  // pressures (fluid and boundary), accelerations.
  template <simd::Target T>
  void forces();
  // Fluid-to-boundary partners and the transpose, at every list build, from the positions
  // (x, y, z by slot) the fluid list was built on.
  void list_boundary(const double* x, const double* y, const double* z);
  // The boundary particles' pressures from the fluid pressures p (b_pressure_, b_rho_, b_p_over_rho2_).
  template <simd::Target T>
  void boundary_pressures(const double* p, const Vec3& gravity);
  template <simd::Target T>
  void solve_incompressible();  // IISPH: pressures and accelerations from the densities
  // Solids: their samples placed at the poses of set_solids, partners found in the fluid's
  // grid of the last build (every step: they move), their pressures, and their forces.
  void sample_solids();
  void place_solids();
  void list_solids();
  template <simd::Target T>
  void solid_pressures(const double* p, const Vec3& gravity);
  template <simd::Target T>
  void sum_solid_forces();

  SphSettings s_;
  ParticleSet p_, b_;
  WendlandC2 kernel_;
  double mass_ = 0, c_ = 0, eos_b_ = 0;
  std::uint64_t step_ = 0;
  double time_ = 0;
  SortedNeighbors neighbors_;  // the fluid, in grid order, and its Verlet list
  double skin_ = 0;
  UniformGrid boundary_grid_;
  AlignedVector<double> rho_, pressure_, p_over_rho2_, b_pressure_, b_rho_, b_p_over_rho2_;
  // Fluid → boundary (CSR by fluid slot) and boundary → fluid partners within h + skin.
  AlignedVector<std::uint32_t> fb_begin_, fb_index_, bf_begin_, bf_index_, cursor_;
  // Solids: their poses, per sample the solid (sb_.id) and the offset from its centre; pressures
  // as for the walls; sample → fluid and fluid → sample partners (sf_, fs_, every step).
  std::vector<Solid> solids_;
  ParticleSet sb_;
  AlignedVector<double> sb_offset_[3], sb_pressure_, sb_rho_, sb_p_over_rho2_, sb_fx_, sb_fy_, sb_fz_;
  std::vector<std::uint32_t> solid_begin_;  // samples of solid k: [solid_begin_[k], solid_begin_[k+1])
  AlignedVector<std::uint32_t> sf_begin_, sf_index_, fs_begin_, fs_index_, fs_cursor_;
  // Sample → the walls' and the other solids' samples within h (sw_, ss_): where no fluid fits
  // between two surfaces, each pushes on the other with their pressures (in solids_grid_).
  AlignedVector<std::uint32_t> sw_begin_, sw_index_, ss_begin_, ss_index_;
  UniformGrid solids_grid_;
  std::vector<Vec3> solid_force_, solid_torque_;
  // IISPH per particle: advected velocity and density, d_ii, a_ii, d_ii p_i + Σ_j d_ij p_j
  // (sum_dp_), next pressure.
  AlignedVector<double> vadv_[3], rho_adv_, dii_[3], aii_, sum_dp_[3], p_next_;
  static constexpr std::size_t kErrorBlock = 1024;   // particles per partial sum of the density error
  std::vector<std::array<double, 2>> block_error_;   // per block: error sum, worst error
  AlignedVector<double> q_;              // IISPH sweeps: p / ρ² of each particle
  [[nodiscard]] std::size_t iisph_bytes() const;
  int iterations_ = 0;
  double solver_error_ = 0, solver_max_error_ = 0;
  // A step backend's: the boundary grid's cells as first/last (the bodies' form of it), and the
  // backend's list positions, taken by the host (advance).
  AlignedVector<std::uint32_t> b_first_, b_last_;
  std::shared_ptr<SphBackend> backend_;
  AlignedVector<double> adopted_[3];
};

}  // namespace cascade::models
