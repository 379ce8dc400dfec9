#pragma once
/// \file Sphere DEM: particles in structure-of-arrays form, walls, and the time step
/// (velocity Verlet; grid neighbour list with a skin, each pair once; contact forces summed in
/// an order fixed by the particle ids, so that results are the same for any thread count and
/// any process count). See docs/dem.md.

#include <array>
#include <memory>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cascade/core/math.hpp"
#include "cascade/core/wall.hpp"
#include "cascade/core/aligned_vector.hpp"
#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/halo.hpp"
#include "cascade/grid/neighbor_pairs.hpp"  // BroadPhase

namespace cascade {

class DemEngine;
class StepBackend;  // dem/step_backend.hpp

/// How the force loop runs in parallel (seed 001 compares the two). Each pair is evaluated once,
/// by its lower id. Over space: each worker takes a run of particles in grid order and the list
/// entries of their rows, adds each contact to the owner's sums and leaves the partner its share
/// (force and torque), which the partner adds once every entry is done. Over particle pairs:
/// every entry's results, both sides, are stored, then summed per particle. Both sum in the same
/// order (walls, own row, then the shares by partner id) and so give the same numbers,
/// bit for bit, for any thread count.
enum class ForceStrategy { kSpatial, kPairs };

/// What a DEM run needs besides the particles.
struct DemSettings {
  double dt = 0.0;
  Vec3 gravity{0, 0, 0};
  ContactLaw law = ContactLaw::kHertzMindlin;
  LinearStiffness linear;
  std::vector<Material> materials;
  std::vector<Wall> walls;
  Box domain;
  std::array<bool, 3> periodic{false, false, false};
  /// Neighbour-list skin [m]; 0 chooses 0.3 · the smallest radius.
  double skin = 0.0;
  /// Allow dt above 0.3 of the critical time step (the scene's `force_dt`).
  bool allow_large_dt = false;
  /// Broad phase of the neighbour-list rebuilds: one uniform grid, or the multilevel grid for
  /// very different radii (the lists, and so the results, are the same).
  BroadPhase broadphase = BroadPhase::kUniform;
  double level_ratio = 2.0;  ///< multilevel: cell-size ratio between levels
  int max_levels = 12;       ///< multilevel: at most this many levels
  /// Speed above which a particle counts as blown up [m/s].
  double max_speed = 1e4;
  /// The baseline the Verlet list is measured against: grid and neighbour list rebuilt every
  /// step with no skin (the contacts, and so the results, are the same).
  bool rebuild_every_step = false;
  ForceStrategy strategy = ForceStrategy::kSpatial;  ///< scene: [parallel] strategy
  /// Keep the energy ledger: the energy the contacts dissipate (DemStats::dissipated; the
  /// scene's `[output] energy`). Off, the force pass does not compute it.
  bool energy_ledger = false;
};

/// Per-particle state in structure-of-arrays form. Index = storage slot (reordered for
/// locality at every neighbour-list rebuild); `id` is the particle's stable identity.
struct Particles {
  AlignedVector<double> x, y, z, vx, vy, vz, wx, wy, wz;  // position, velocity, spin
  // Force and torque of the last evaluation: contacts and walls. Gravity is not in fx, fy, fz:
  // the kick adds it (a pass and a division per particle fewer); State::force adds it back.
  AlignedVector<double> fx, fy, fz, tx, ty, tz;
  AlignedVector<double> radius, inv_mass, inv_inertia;
  std::vector<std::uint32_t> id;
  std::vector<std::int32_t> material;
  [[nodiscard]] std::size_t size() const { return x.size(); }
  /// Appends one particle (mass and inertia from its material's density).
  void add(std::uint32_t id, double r, const Material& m, int material_index, Vec3 position,
           Vec3 velocity, Vec3 spin);
  /// Copies particle `from` over slot `to` (compaction), or appends particle i of `other`.
  void copy_slot(std::size_t from, std::size_t to);
  void append(const Particles& other, std::size_t i);
  /// Keeps the first n particles.
  void truncate(std::size_t n);
};

/// Every per-particle array of doubles, in one fixed order (reordering, compaction, the records
/// of gathered states and migrations).
inline constexpr std::array<AlignedVector<double> Particles::*, 18> kParticleArrays = {
    &Particles::x,  &Particles::y,  &Particles::z,  &Particles::vx, &Particles::vy,     &Particles::vz,
    &Particles::wx, &Particles::wy, &Particles::wz, &Particles::fx, &Particles::fy,     &Particles::fz,
    &Particles::tx, &Particles::ty, &Particles::tz, &Particles::radius, &Particles::inv_mass,
    &Particles::inv_inertia};

/// f(array) for every array of kParticleArrays (P: Particles or const Particles).
template <class P, class F>
void for_each_array(P& p, F&& f) {
  for (auto member : kParticleArrays) f(p.*member);
}

/// Energies and contact statistics of the current state.
struct DemStats {
  double kinetic = 0, rotational = 0, potential = 0, elastic = 0;
  std::size_t contacts = 0;    ///< particle–particle and particle–wall contacts
  double max_overlap = 0;      ///< largest overlap [m]
  /// With the energy ledger: the energy the contacts have dissipated since the run began [J]
  /// (damping, friction, rolling friction; contact_model.hpp's ContactForces).
  double dissipated = 0;
};

/// The sphere DEM solver.
class DemSystem {
 public:
  /// Validates the settings and the particles (throws cascade::Error naming the particle,
  /// material or wall) and computes the initial forces. With a `halo` (domain decomposition,
  /// docs/parallel.md) every process passes all particles and keeps those it owns; the halo
  /// must outlive the system.
  DemSystem(DemSettings settings, Particles particles, Halo* halo = nullptr);
  DemSystem(const DemSystem& other);  ///< an independent copy (the same run from here)
  DemSystem& operator=(const DemSystem& other);
  DemSystem(DemSystem&&) noexcept;
  DemSystem& operator=(DemSystem&&) noexcept;
  ~DemSystem();

  /// Advances one time step. Throws cascade::Error naming the particle and the step when a
  /// particle leaves a non-periodic domain or blows up (NaN, speed above max_speed).
  void step();

  /// How advance() leaves its last step: closed (the second half kick given), or open (that
  /// kick left for later, so that the next call fuses it with its first pass).
  enum class StepEnd : std::uint8_t { kClosed, kOpen };
  /// Advances `steps` time steps: the same state, bit for bit, as `steps` calls of step(),
  /// in less time — between two steps of one call, the second half kick of the one and the
  /// first half kick and drift of the next are one pass over the particles. With
  /// StepEnd::kOpen (a driver that steps a few at a time and reads positions in between, as a
  /// Python callback does) the last step's second half kick waits: the next advance() or
  /// start_step() fuses it, and every other call gives it first (close_step()), so that what
  /// they read or change is the whole step's — except open_particles(). The same bits either
  /// way. With a halo the step is always closed.
  void advance(std::uint64_t steps, StepEnd end = StepEnd::kClosed);
  /// Gives an open step its second half kick (and its blow-up check: cascade::Error as step());
  /// nothing if none is open.
  void close_step();
  [[nodiscard]] bool step_open() const;

  /// One step in two phases, for a World that adds forces of other groups (sphere–body
  /// contacts): start_step() moves the particles (first half kick, drift, neighbour list) and
  /// computes their own forces; the caller adds its forces to coupled_forces() (owned slots);
  /// finish_step() gives the second half kick. start_step() + finish_step() is step(), bit for
  /// bit. Not with a halo (a World runs on one process).
  void start_step();
  void finish_step();
  /// Where coupled forces and torques go between start_step() and finish_step(): per owned slot,
  /// without gravity (the kick adds it).
  struct ForceArrays {
    double *fx, *fy, *fz, *tx, *ty, *tz;
  };
  [[nodiscard]] ForceArrays coupled_forces();

  /// The owned particles come first (owned_count()); with a halo, ghost copies follow. Closes
  /// an open step (not thread-safe then).
  [[nodiscard]] const Particles& particles() const;
  /// The particles as they are, an open step left open: positions, radii, ids, materials and
  /// masses are the step's; velocities, spins, forces and torques lack its last half kick.
  [[nodiscard]] const Particles& open_particles() const;
  [[nodiscard]] std::size_t owned_count() const;
  /// The decomposition this system runs in (nullptr: one process).
  [[nodiscard]] Halo* halo() const;
  [[nodiscard]] const DemSettings& settings() const;
  [[nodiscard]] std::uint64_t step_count() const;
  [[nodiscard]] double time() const;
  /// Over all processes (collective with a halo).
  [[nodiscard]] DemStats stats() const;
  /// Smallest critical time step over particles and pairs (Rayleigh for Hertz, sqrt(m*/k) for
  /// the linear law).
  [[nodiscard]] double critical_time_step() const;
  /// The sphere that would sink deepest into a rigid floor under its own weight (Hertz or the
  /// linear law, with this run's gravity), as a fraction of its radius, and its id: a large
  /// value means implausible material data (E = 70 Pa for aluminium), worth a warning.
  struct RestOverlap {
    double fraction = 0;
    std::uint32_t id = 0;
  };
  [[nodiscard]] RestOverlap rest_overlap() const;
  /// The contact coefficients of materials a and b (b < 0: a rigid body without material), as
  /// every contact of this system uses them (and contacts with other groups too).
  [[nodiscard]] const PairCoefficients& contact_coefficients(int a, int b) const;
  /// Neighbour-list rebuilds so far.
  [[nodiscard]] std::uint64_t rebuilds() const;
  /// Changes at every rebuild (storage order, particles in or out, a restore), never repeats:
  /// what a list kept by slot from the last rebuild is valid for.
  [[nodiscard]] std::uint64_t list_version() const;
  /// The neighbour-list skin: no particle moves more than half of it between rebuilds.
  [[nodiscard]] double skin() const;
  /// Bytes held by the particles, the grid, the neighbour list and the contact history.
  [[nodiscard]] std::size_t memory_bytes() const;

  /// The complete dynamic state, in id order whatever the storage order (equal states are
  /// equal checkpoint files): restoring it continues the run bit for bit. With a halo, state() gathers every process's particles on the first
  /// (collective; the others get only step and time) into the state one process would hold,
  /// and restore() keeps the particles this process owns: any process count resumes any
  /// checkpoint.
  struct State {
    Particles particles;
    std::uint64_t step = 0, rebuilds = 0;
    double time = 0;
    std::vector<std::uint32_t> nbr_begin, nbr, wall_begin, wall;
    std::vector<double> xi, wall_xi, x0, y0, z0;
    Vec3 gravity{0, 0, 0};  // of the settings (not in particles.fx: see Particles)
    double dissipated = 0;  ///< the energy ledger's total (every process's)
    /// The whole force on particle i: contacts, walls and gravity.
    [[nodiscard]] Vec3 force(std::size_t i) const {
      const double m = 1.0 / particles.inv_mass[i];
      return {particles.fx[i] + m * gravity[0], particles.fy[i] + m * gravity[1], particles.fz[i] + m * gravity[2]};
    }
  };
  [[nodiscard]] State state() const;
  /// Replaces the dynamic state; throws cascade::Error if it does not fit these settings. The
  /// particle count may differ from the system's (a run with insertion or removal).
  void restore(State state);

  /// This process's part of the state, not gathered (not collective): its owned particles in id
  /// order as records of doubles — per particle the kParticleArrays, id, material, position at
  /// the last rebuild, the partner count, (partner id, spring as this particle sees it) per
  /// partner, the wall count, (wall, spring) per wall. The parts of all processes together are
  /// the state (parallel checkpoints: one file per process, docs/parallel.md).
  struct LocalState {
    std::uint64_t step = 0, rebuilds = 0;
    double time = 0;
    std::uint64_t total = 0;  ///< particles on all processes
    std::size_t count = 0;    ///< particles in `records`
    /// The energy ledger: this process's part when written; when read, the whole (a restore
    /// gives it to the first process).
    double dissipated = 0;
    std::vector<double> records;
    static constexpr std::size_t kId = kParticleArrays.size(), kMaterial = kId + 1, kReference = kId + 2,
                                 kPartners = kId + 5;
    /// The length of the record that starts at `at`, or 0 if it would run past the end (a
    /// damaged file). Its first three doubles are the position.
    [[nodiscard]] static std::size_t record_length(std::span<const double> records, std::size_t at);
  };
  [[nodiscard]] LocalState local_state() const;
  /// The owned particles in id order, without the neighbour rows (a process's piece of a frame;
  /// not collective).
  [[nodiscard]] State owned_particles() const;
  /// Replaces the dynamic state by the union of what every process passes (collective with a
  /// halo; each particle from one process, whichever: the rebuild sends it to its owner).
  /// cascade::Error as restore(State), and for records that are damaged.
  void restore(LocalState state);

  /// Between steps: adds particles (insertion), with ids no particle has; they join the
  /// neighbour list at once (a rebuild). cascade::Error, leaving the system as it was, for an
  /// invalid particle (as at construction), a reused id (on this process), or one too small
  /// for dt. With a halo, collective: every process passes the new particles it owns (perhaps
  /// none), and a refusal on one is a CollectiveError on all.
  void add_particles(const Particles& added);
  /// Between steps: removes the particles with these ids (an outlet); unknown ids are
  /// ignored. Their springs go with them; the rest continue unchanged. With a halo,
  /// collective: every process passes the ids it owns (perhaps none).
  void remove_particles(std::span<const std::uint32_t> ids);

  /// One contact now (output for analysis): the particle, its partner (another particle, a
  /// plane wall or, in a World, a mesh body), the point (mid-overlap), the unit normal from the particle
  /// towards the partner, the force on the particle (normal and tangential parts) and the
  /// overlap. The forces are the law's at the current positions, velocities and springs.
  struct ContactRecord {
    enum class Partner : std::uint8_t { kParticle, kPlane, kBody };
    std::uint32_t id = 0;
    Partner kind = Partner::kParticle;
    std::uint32_t partner = 0;  ///< a particle's id, a plane wall's index or a mesh body's id
    Vec3 point{}, normal{}, normal_force{}, tangential_force{};
    double overlap = 0;
  };
  /// Every particle and plane contact of the owned particles, each pair once (in the row of its
  /// lower id), by (id, kind, partner). With a halo, collective: the first process gets every
  /// process's, the others none; the ghosts' velocities are those of their last refresh (between
  /// steps, the middle of the step: call refresh_ghosts() first for the owners' own). Allocates
  /// (output, not the step).
  /// `walls_only`: the plane contacts alone (the loads on named walls in stats.csv: a
  /// process gathers no particle pairs for them).
  [[nodiscard]] std::vector<ContactRecord> contact_records(bool walls_only = false) const;
  /// This process's part of contact_records(): the contacts in its owned particles' rows (over
  /// all processes every pair once), sorted the same way; not collective (a piece of the
  /// contacts output, docs/parallel.md). Without a halo, all of them.
  [[nodiscard]] std::vector<ContactRecord> local_contact_records() const;
  /// Every contact of this process's owned particles, sorted as contact_records(): its own rows
  /// and, for the pairs whose lower id is a ghost here, the ghost's row (the same doubles as its
  /// owner's); not collective (the particles' stress in pieces). Without a halo, all of them.
  [[nodiscard]] std::vector<ContactRecord> owned_particle_contacts() const;
  /// With a halo, the ghosts' positions, velocities and spins from their owners now (collective;
  /// the next step refreshes them anyway, so results do not change). Without, nothing.
  void refresh_ghosts();

  /// Between steps (staged runs): gravity from now on; a plane wall taken out (inactive: no
  /// contacts, its springs dropped) or put back; a material's friction, restitution, rolling
  /// friction (its elastic constants and density stay: cascade::Error if they differ).
  void set_gravity(const Vec3& g);
  void set_wall_active(std::size_t wall, bool active);
  [[nodiscard]] bool wall_active(std::size_t wall) const;
  /// How far apart two surfaces still interact (the longest liquid bridge's rupture distance;
  /// 0: only in contact).
  [[nodiscard]] double interaction_range() const;
  void set_material(std::size_t index, const Material& m);
  /// Between steps: the velocities of the particles with these ids (`v`: vx, vy, vz per id)
  /// [m/s]. cascade::Error, changing nothing, for an id no owned particle has, a value that is
  /// not finite, or a speed above settings().max_speed; ids may repeat (the last wins).
  void set_velocities(std::span<const std::uint32_t> ids, std::span<const double> v);
  /// Between steps: places the particles with these ids at `x` (x, y, z per id) [m], as if
  /// taken out and inserted there (add_particles): each keeps its id, size, material, velocity
  /// and spin, loses its contact history (springs), and has no force until the next step's
  /// evaluation; the others keep theirs (their forces are the last step's until then). A
  /// periodic axis wraps the coordinate into the domain. cascade::Error, changing nothing, for
  /// an id no particle has, a value that is not finite, or a position outside the domain (on an
  /// axis that is not periodic); ids may repeat (the last wins). One process only.
  void set_positions(std::span<const std::uint32_t> ids, std::span<const double> x);
  /// While on, arrays that an insertion's growth replaces stay allocated (no longer updated)
  /// until it is turned off, instead of being freed: what a NumPy view taken on them before
  /// reads stays memory (the Python module turns it on while such views live).
  void retain_replaced_storage(bool on);

  /// Runs the steps of advance() and step() on `backend` (a GPU: docs/gpu.md; nullptr: the
  /// CPU's own loops again): the same bits as the CPU where the backend rounds as the host does.
  /// The particles go to the backend at the start of each call and come back at its end, and
  /// around each neighbour-list rebuild (built on the host); the step is always closed.
  /// start_step() / finish_step() stay on the CPU. Copies of the system share the backend.
  /// The energy ledger's sums stay on the host (each step's per-particle dissipation comes back
  /// for them, in slot order: the CPU's bits). cascade::Error with a halo.
  void set_step_backend(std::shared_ptr<StepBackend> backend);
  [[nodiscard]] const StepBackend* step_backend() const;

 private:
  friend class SphereBodyContacts;  // hands the engines to its own (src/dem)
  std::unique_ptr<DemEngine> e_;  // everything else: src/dem/dem_engine.hpp
  DemEngine& closed() const;      // e_, an open step closed first
};

}  // namespace cascade
