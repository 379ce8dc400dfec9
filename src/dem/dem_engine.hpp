#pragma once
/// \file The sphere DEM system's inside (DemSystem, include/cascade/dem/dem_system.hpp, hands
/// every call to it): the arrays, the neighbour list and the share store, the force pass and
/// the integrator. Its members are defined in dem_system, dem_rebuild, dem_forces,
/// dem_integrate, dem_state and dem_flow .cpp. Internal to src/dem.

#include <array>
#include <memory>
#include <cstdint>
#include <span>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/balanced_chunks.hpp"
#include "cascade/core/meeting_tiles.hpp"
#include "cascade/dem/dem_bodies.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/step_backend.hpp"
#include "cascade/grid/multilevel_grid.hpp"
#include "cascade/grid/neighbor_list.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

namespace dem_detail {
struct ContactBatch;
struct ContactSources;
}  // namespace dem_detail

class DemEngine {
 public:
  // DemSystem's interface (its header documents each call).
  DemEngine(DemSettings settings, Particles particles, Halo* halo = nullptr);
  void step();
  void advance(std::uint64_t steps, bool leave_open = false);
  void close_step();
  [[nodiscard]] bool step_open() const { return kick_pending_; }
  void start_step();
  void finish_step();
  using ForceArrays = DemSystem::ForceArrays;
  [[nodiscard]] ForceArrays coupled_forces() {
    return {p_.fx.data(), p_.fy.data(), p_.fz.data(), p_.tx.data(), p_.ty.data(), p_.tz.data()};
  }
  [[nodiscard]] const Particles& particles() const { return p_; }
  [[nodiscard]] std::size_t owned_count() const { return n_own_; }
  [[nodiscard]] Halo* halo() const { return halo_; }
  [[nodiscard]] const DemSettings& settings() const { return s_; }
  [[nodiscard]] std::uint64_t step_count() const { return step_; }
  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] DemStats stats() const;
  [[nodiscard]] double critical_time_step() const { return dt_critical_; }
  using RestOverlap = DemSystem::RestOverlap;
  [[nodiscard]] RestOverlap rest_overlap() const { return rest_overlap_; }
  [[nodiscard]] const PairCoefficients& contact_coefficients(int a, int b) const {
    return coefficients(a, b < 0 ? static_cast<int>(nm_) : b);
  }
  [[nodiscard]] std::uint64_t rebuilds() const { return rebuilds_; }
  [[nodiscard]] std::uint64_t list_version() const { return list_version_; }
  [[nodiscard]] double skin() const { return skin_; }
  [[nodiscard]] std::size_t memory_bytes() const;
  using State = DemSystem::State;
  [[nodiscard]] State state() const;
  void restore(State state);
  using LocalState = DemSystem::LocalState;
  [[nodiscard]] LocalState local_state() const;
  [[nodiscard]] State owned_particles() const;
  void restore(LocalState state);
  void add_particles(const Particles& added);
  void remove_particles(std::span<const std::uint32_t> ids);
  using ContactRecord = DemSystem::ContactRecord;
  // Which contacts contact_records lists: every process's on the first (gathered), those in this
  // process's owned rows (each pair once over all processes), or every contact of an owned
  // particle (the pairs with a ghost from either side's row: those across processes twice over all).
  enum class RecordScope { kGathered, kOwnRows, kOwnedParticles };
  [[nodiscard]] std::vector<ContactRecord> contact_records(bool walls_only = false,
                                                           RecordScope scope = RecordScope::kGathered) const;
  void refresh_ghosts() {
    if (halo_) halo_->refresh(p_);
  }
  void set_gravity(const Vec3& g) { s_.gravity = g; }
  void set_wall_active(std::size_t wall, bool active);
  [[nodiscard]] bool wall_active(std::size_t wall) const { return wall_active_[wall] != 0; }
  [[nodiscard]] double interaction_range() const { return range_; }
  void set_material(std::size_t index, const Material& m);
  void set_velocities(std::span<const std::uint32_t> ids, std::span<const double> v);
  void set_positions(std::span<const std::uint32_t> ids, std::span<const double> x);
  // The owned slots of these ids (`values`: 3 per id); cascade::Error naming `what` otherwise.
  [[nodiscard]] std::vector<std::size_t> owned_slots(std::span<const std::uint32_t> ids, std::size_t values,
                                                     const char* what) const;
  void retain_replaced_storage(bool on) {
    retain_replaced_ = on;
    if (!on) retired_.clear();
  }
  void set_step_backend(std::shared_ptr<StepBackend> backend);
  [[nodiscard]] const StepBackend* step_backend() const { return backend_.get(); }
  // The step's arrays as the per-element bodies see them (dem/dem_bodies.hpp): the pairs
  // strategy's (with its per-entry scratch, `scratch`), and what a backend copies. One process
  // only (no ghosts); the walls as they are now.
  [[nodiscard]] dem::StepView step_view(bool scratch);
  // The bodies' integrator constants (kick.inl's).
  [[nodiscard]] dem::KickConstants kick_constants() const;

 private:
  void check_particles() const;
  [[nodiscard]] double critical_step_of(std::size_t slot) const;  // Rayleigh (Hertz) or sqrt(m*/k) (linear)
  void check_time_step() const;  // dt against 0.3 of dt_critical_
  void compute_coefficients();   // coefficients_, any_extras_ and range_ from the materials
  void update_range();           // range_ from the materials and the largest radius
  [[nodiscard]] std::size_t all_processes(std::size_t count) const;  // summed over the processes (collective)
  void check_walls_at_start() const;  // no particle behind a plane wall or deep in one
  void keep_history();     // the set springs of the owned particles into hist_, by partner id
  void rebuild(bool carry);  // (exchange,) reorder, grid, neighbour list, hist_ carried over
  // rebuild(true) on backend_ where it can (one process, the uniform grid): false where not.
  bool rebuild_on_backend();
  // The host's arrays from backend_'s after `builds` rebuilds there (its order, list, springs).
  void adopt_backend_list(std::uint64_t builds);
  void finish_list();  // a rebuild's last part: the wall slots, the strategies' scratch, the counts
  [[nodiscard]] GridSpec list_grid_spec() const;  // the list's grid: its cell, the domain
  void broadphase_positions();  // bx_, by_, bz_: ghosts moved to the periodic image nearest this sub-domain
  [[nodiscard]] State gather_state() const;
  [[nodiscard]] std::uint64_t first_bad(std::size_t bad) const;  // the id at slot bad (any process), or none
  void compute_forces();   // forces and torques; advances the tangential springs by dt
  // The kick passes: kSecondHalf the previous step's second half kick (returns the first slot
  // that blew up, or n_own_), kFirstHalf this step's first half kick and drift (the largest
  // squared move since the last rebuild, the first slot out of the domain).
  template <bool kSecondHalf, bool kFirstHalf>
  std::size_t kick_pass(double* max_move2 = nullptr, std::size_t* outside = nullptr);
  template <bool kSecondHalf, bool kFirstHalf, bool kWrap>  // one worker's slots [b, e) of kick_pass
  void kick_range(std::size_t b, std::size_t e, double& max_move2, std::size_t& blown, std::size_t& outside);
  void kick_and_drift(bool finish_previous);  // a step up to the forces: the kicks, the drift, checks, rebuild or refresh
  void advance_on_backend(std::uint64_t steps);  // advance() on backend_ (closed)
  void throw_if_blown_up(std::size_t bad) const;  // collective with a halo
  void throw_if_outside(std::size_t bad) const;   // the slot that left the domain or is not finite (collective)
  void prepare_pair_strategy();  // per-entry results of both sides (pairs strategy)
  // The spatial strategy: init_forces starts the sums of owned rows [b, e) (walls);
  // scan_entries adds list entries [b, e) (of owned rows, or of ghost rows, which only hand out
  // shares) and returns e, or the entry it stopped at when the share store was full.
  void init_forces(std::size_t b, std::size_t e);
  template <bool kOwnedRows>
  std::size_t scan_entries(std::size_t b, std::size_t e, std::size_t& pos, std::size_t& end);  // [pos, end): the worker's block of shares
  template <bool kOwnedRows, ContactLaw kLaw, bool kWrap, bool kBridges>  // the scan, for one law, with or without
                                                                        // periodic axes and liquid bridges
  std::size_t scan_entries(std::size_t b, std::size_t e, std::size_t& pos, std::size_t& end);
  template <bool kOwnedRows, ContactLaw kLaw>
  void contact_batch(dem_detail::ContactBatch& batch);  // the batch's contacts, into sums and shares; empties it
  [[nodiscard]] dem_detail::ContactSources contact_sources();  // what the batched laws read (and the springs they advance)
  void add_shares(std::size_t b, std::size_t e);  // the partners' shares into f and t of [b, e)
  void finish_forces();  // the pending shares added (where no second half kick follows compute_forces)
  template <ContactLaw kLaw>
  void batched_wall_contacts(std::size_t b, std::size_t e);  // those of [b, e), added to the forces (SIMD)
  void pair_strategy_forces();  // compute_forces for ForceStrategy::kPairs
  void add_to_ledger();  // this evaluation's step_dissipated_ into dissipated_ (slot order)
  [[nodiscard]] std::size_t coefficient_index(int a, int b) const {  // materials a, b (nm: a rigid wall)
    return static_cast<std::size_t>(a) * (nm_ + 1) + static_cast<std::size_t>(b);
  }
  [[nodiscard]] const PairCoefficients& coefficients(int a, int b) const { return coefficients_[coefficient_index(a, b)]; }

  // Minimum image on the periodic axes (d = x_j - x_i); the one rule for forces and stats.
  void min_image(double* d) const {
    if (!any_periodic_) return;
    for (int a = 0; a < 3; ++a) d[a] -= period_[a] * std::nearbyint(d[a] * inv_period_[a]);
  }

  DemSettings s_;
  Particles p_;
  Halo* halo_ = nullptr;
  std::size_t n_own_ = 0;    // owned particles: slots [0, n_own_); ghosts after them
  std::size_t n_total_ = 0;  // particles over all processes
  double period_[3]{}, inv_period_[3]{};  // domain extent on periodic axes, 0 elsewhere
  bool any_periodic_ = false;
  std::uint64_t step_ = 0;
  double time_ = 0;
  double dt_critical_ = 0;
  RestOverlap rest_overlap_;
  double skin_ = 0;
  double max_radius_ = 0;
  std::uint64_t rebuilds_ = 0;
  std::uint64_t list_version_ = 0;  // rebuilds in this object's life (rebuilds_ is restored from checkpoints)

  // Coefficients per material pair (and per material against a rigid wall: index nm).
  std::size_t nm_ = 0;
  std::vector<PairCoefficients> coefficients_;  // (nm + 1) x (nm + 1)
  std::vector<std::uint8_t> wall_active_;        // per plane wall: 0 once taken out
  double range_ = 0;  // how far apart surfaces still interact: a liquid bridge or a JKR neck (0: in contact only)
  double bridge_range_ = 0;  // the longest liquid bridge
  double jkr_break_ = 0;     // a JKR neck breaks at a gap of jkr_break_ R*^{1/3}: the largest of the pairs
  bool any_extras_ = false;                     // some pair has rolling friction or cohesion

  UniformGrid grid_;             // sorts the particles; finds the pairs with kUniform
  MultilevelGrid multilevel_;    // finds the pairs with kMultilevel
  AlignedVector<double> reach_;
  // Neighbour list, half: each pair once, in the row of its lower id, rows in ascending partner
  // id (CSR by slot; with a halo ghosts have rows too, for their owned partners); an entry's
  // kSpringSet bit says its spring is set. The reverse list: for each owned particle the
  // entries where it is the partner, in ascending owner id.
  NeighborList list_;
  std::vector<std::uint32_t> rev_begin_, rev_;
  BalancedChunks force_chunks_;  // the force loop's rows per pair of workers, by measured time
  MeetingTiles force_tiles_;     // and within a pair, taken from both ends
  BalancedChunks kick_chunks_;   // the kick's (which adds the shares) per pair of workers, by measured time
  MeetingTiles kick_tiles_;      // and within a pair, taken from both ends
  AlignedVector<double> xi_;        // tangential spring per entry, 3 doubles, as the owner sees it
  std::vector<std::uint32_t> owner_;  // per entry: the row it is in
  // Spatial strategy: the partner's share of each touching entry (-force, partner's torque: 6
  // doubles) in a store that workers take in blocks; share_at_ says where (while the entry's
  // kSpringSet bit says it touches). Grown, and the scan resumed, when a step needs more.
  std::vector<std::uint32_t> share_at_;
  std::vector<std::uint8_t> has_share_;  // per owned particle: some share waits for it
  AlignedVector<double> shares_;
  std::size_t share_next_ = 0;  // the next free share (taken with atomic_ref)
  std::size_t share_peak_ = 0;  // the most shares a step took since the store was last looked at
  std::size_t steps_since_store_check_ = 0;
  void give_back_shares();  // the share store shrunk to what recent steps took, if far larger
  bool retain_replaced_ = false;  // growth keeps the replaced arrays in retired_ (views on them live)
  std::vector<Particles> retired_;
  bool kick_pending_ = false;   // advance(steps, true) left the last step's second half kick for later
  bool shares_pending_ = false;  // compute_forces left shares for the next kick to add
  bool forces_clear_ = false;    // the first half kick left every force and torque zero
  // Per worker: the entries left of its tile of owned rows, its next ghost entry, its block of
  // the share store.
  std::vector<std::array<std::size_t, 5>> resume_;
  AlignedVector<double> entry_force_;  // pairs strategy: both sides' force and torque per entry, 12 doubles
  AlignedVector<double> entry_dissipated_;  // pairs strategy with the energy ledger: per entry
  std::vector<PlaneWall> plane_walls_;  // s_.walls as the bodies read them (step_view)
  std::shared_ptr<StepBackend> backend_;     // where advance() runs the bodies (null: here)
  // The energy ledger (settings' energy_ledger): what each owned particle's contacts (its row's
  // pairs, its walls) dissipated in the last evaluation, and the sum of all evaluations.
  AlignedVector<double> step_dissipated_;
  double dissipated_ = 0;
  // Wall candidates (walls within r + skin at the last rebuild): CSR by slot.
  std::vector<std::uint32_t> wall_begin_, wall_;
  AlignedVector<double> wall_xi_;   // tangential spring per wall candidate, 3 doubles
  std::vector<std::uint32_t> near_wall_;  // the owned slots with wall candidates, ascending
  AlignedVector<float> x0_, y0_, z0_;  // positions at the last rebuild (rounding in move_limit2_)
  double move_limit2_ = 0;             // squared displacement that triggers a rebuild
  // Scratch for rebuilds (kept to avoid reallocation).
  CarriedHistory hist_;                 // springs by old slot (and across processes)
  std::vector<double> scratch_;  // reordering, while xi_ is too short to serve
  std::vector<std::uint32_t> from_, slot_;  // new slot -> old index; grid slot -> new slot
  AlignedVector<double> bx_, by_, bz_;  // broad-phase positions (with a halo)
  static constexpr std::uint32_t kWallTag = 0x80000000u;  // in hist_.key: a wall, not a particle id
  static constexpr std::uint64_t kNone = ~std::uint64_t{0};
};

}  // namespace cascade
