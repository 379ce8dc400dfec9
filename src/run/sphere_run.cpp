// The run of a sphere scene, on one process or several (each holds the particles of its
// sub-domain and writes its piece of the output, docs/parallel.md).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>

#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/halo.hpp"
#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/io/coarse_grain.hpp"
#include "cascade/io/contact_output.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/parallel/processes.hpp"
#include "kinds.hpp"
#include "run_hooks.hpp"
#include "run_support.hpp"

namespace cascade::run_detail {

namespace {

// The most memory this process has held (resident, bytes): Linux's VmHWM; 0 where unknown.
double peak_memory_bytes() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  double kib = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::strncmp(line, "VmHWM:", 6) == 0) kib = std::strtod(line + 6, nullptr);
  std::fclose(f);
  return kib * 1024.0;
}

// With several processes the time loop keeps and saves each process's own part of the state
// (the last good one, checkpoints): nothing is gathered for them.
struct OwnParts {
  DemSystem& sys;
  using State = DemSystem::LocalState;
  [[nodiscard]] State state() const { return sys.local_state(); }
  [[nodiscard]] double critical_time_step() const { return sys.critical_time_step(); }
  [[nodiscard]] std::uint64_t step_count() const { return sys.step_count(); }
  [[nodiscard]] double time() const { return sys.time(); }
  void advance(std::uint64_t steps) { sys.advance(steps); }
};

class SphereRun final : public Simulation {
 public:
  SphereRun(Scene scene, const RunOptions& o, std::unique_ptr<Halo> halo)
      : Simulation(std::move(scene)), n_(scene_.sphere_count), halo_(std::move(halo)), flow_(scene_, n_),
        events_(scene_), planes_(scene_) {
    const bool root = process_rank() == 0;
    sys_ = built(scene_, [&] {
      if (!halo_) halo_ = make_halo(scene_.settings, scene_.parallel);
      return std::make_unique<DemSystem>(scene_.settings, std::move(scene_.particles), halo_.get());
    });
    DemSystem& sys = *sys_;
    if (scene_.device == Device::gpu) sys.set_step_backend(gpu::make_dem_backend());  // (make_simulation checked it can)
    if (const DemSystem::RestOverlap sink = sys.rest_overlap(); sink.fraction > 0.05 && root)
      std::fprintf(stderr,
                   "cascade run: warning: particle %u would sink %.3g %% of its radius into a rigid floor under its own "
                   "weight: are the materials' youngs_modulus [Pa] and density [kg/m^3] right?\n",
                   sink.id, 100.0 * sink.fraction);
    const bool resuming = !o.resume.empty();
    if (resuming) restore(o.resume);
    const std::string& dir = scene_.output.dir;
    if (root) {
      write_walls_vtp(dir, scene_.settings, scene_.output.format);
      series_.emplace(dir);
      contacts_.emplace(dir, "contacts.pvd");
      fields_.emplace(dir, "fields.pvd");
      if (resuming) continue_outputs(dir, sys.step_count(), {&*series_, &*contacts_, &*fields_});
      std::vector<std::string> columns = models::probe_columns(scene_.probes);
      for (const std::string& c : planes_.columns()) columns.push_back(c);
      for (const std::string& c : flow_.flow().columns()) columns.push_back(c);
      stats_.emplace(dir, resuming, columns, scene_.output.energy);
      trajectory_.emplace(dir, scene_.output.trajectory, resuming);
    }
    Boundaries between = both(events_.boundaries(sys), flow_.boundaries(
        sys, [this](const Particles& added) { sys_->add_particles(added); },
        [this](std::span<const std::uint32_t> ids) { sys_->remove_particles(ids); }));
    // Several processes write parallel checkpoints (a piece each and an index); any checkpoint
    // resumes on any process count.
    if (halo_) {
      parts_.emplace(OwnParts{sys});
      pieces_.emplace(*parts_, scene_, resuming, n_, scene_.settings.dt, "particles", [this](bool files) { frame(files); },
                      [this](const DemSystem::LocalState& st) { return write_pieces(st); }, 0.15, between, o.quiet);
    } else {
      whole_.emplace(sys, scene_, resuming, n_, scene_.settings.dt, "particles", [this](bool files) { frame(files); },
                     [this](const DemSystem::State& st) {
                       return write_checkpoint(scene_.output.dir, st, scene_.settings, flow_.state_for(st.step));
                     },
                     0.15, between, o.quiet);
    }
  }

  [[nodiscard]] const char* kind() const override { return "spheres"; }
  [[nodiscard]] std::uint64_t step_count() const override { return sys_->step_count(); }
  [[nodiscard]] double time() const override { return sys_->time(); }
  [[nodiscard]] double dt() const override { return scene_.settings.dt; }
  void set_gravity(const Vec3& g) override { sys_->set_gravity(g); }
  [[nodiscard]] Vec3 gravity() const override { return sys_->settings().gravity; }
  void set_velocities(std::span<const std::uint32_t> ids, std::span<const double> v) override {
    sys_->set_velocities(ids, v);
  }
  void set_positions(std::span<const std::uint32_t> ids, std::span<const double> x) override {
    sys_->set_positions(ids, x);
  }
  [[nodiscard]] const DemSystem* spheres() const override { return sys_.get(); }
  RunResult run_to(std::uint64_t last) override { return pieces_ ? pieces_->run_to(last) : whole_->run_to(last); }
  void retain_replaced_storage(bool on) override { sys_->retain_replaced_storage(on); }
  void leave_steps_open(bool open) override {
    if (whole_) whole_->leave_steps_open(open);  // (the pieces' OwnParts always close: a halo)
  }
  std::string checkpoint() override { return pieces_ ? pieces_->save_now() : whole_->save_now(); }
  [[nodiscard]] const std::string& interrupted_at() const override {
    return pieces_ ? pieces_->interrupted_at() : whole_->interrupted_at();
  }

  void finish(const RunResult& r) override {
    if (r.status == 0) (void)(pieces_ ? pieces_->finish() : whole_->finish());
    const DemSystem& sys = *sys_;
    const DemStats st = sys.stats();
    print_rate(sys.step_count(), sys.time(), r, flow_.empty() ? n_ : sys.particles().size());
    std::printf("contacts %zu, max overlap %.3g m, neighbour-list rebuilds %llu\n", st.contacts, st.max_overlap,
                static_cast<unsigned long long>(sys.rebuilds()));
    print_energies(st.kinetic, st.rotational, st.potential, st.elastic,
                   scene_.output.energy ? std::optional<double>(st.dissipated) : std::nullopt);
    const double peak = peak_memory_bytes();
    if (halo_) {
      double total[1] = {peak};
      halo_->sum(total);
      std::printf("peak memory per process: largest %.0f MB, mean %.0f MB\n", halo_->max(peak) / 1e6,
                  total[0] / process_count() / 1e6);
      const DecompositionReport d = report(*halo_);
      std::printf("processes %d (%d x %d x %d), particle imbalance %.1f %% (max / mean - 1), boundaries moved %d times; "
                  "process 0 holds %.0f ghosts and sends %.0f bytes in %.0f messages per step\n",
                  process_count(), d.dims[0], d.dims[1], d.dims[2], 100 * d.imbalance, d.rebalances, d.ghosts,
                  d.halo_bytes_per_step, d.messages_per_step);
    } else if (peak > 0) {
      std::printf("peak memory %.0f MB\n", peak / 1e6);
    }
  }

 private:
  void restore(const std::string& path) {
    DemSystem& sys = *sys_;
    FlowState counters;
    if (is_checkpoint_index(path)) {
      constexpr double kInf = std::numeric_limits<double>::infinity();
      const Box everywhere{{-kInf, -kInf, -kInf}, {kInf, kInf, kInf}};
      Halo* h = halo_.get();
      DemSystem::LocalState state = read_checkpoint_pieces(
          path, scene_.settings, &counters, [h](Vec3 x) { return !h || h->owns(x[0], x[1], x[2]); },
          h ? h->owned_box() : everywhere);
      check_count(state.total, n_, flow_, path);
      events_.replay_before(sys, state.step);
      sys.restore(std::move(state));
    } else {
      DemSystem::State state = read_checkpoint(path, scene_.settings, &counters);
      check_count(state.particles.size(), n_, flow_, path);
      events_.replay_before(sys, state.step);
      sys.restore(std::move(state));
    }
    flow_.restore(std::move(counters));
  }

  std::string write_pieces(const DemSystem::LocalState& st) {
    const std::string path = checkpoint_path(scene_.output.dir, st.step);
    const CheckpointPiece mine = write_checkpoint_piece(path, process_rank(), st);
    // Gathered after every process wrote its piece: the index comes last.
    const std::vector<char> bytes = halo_->gather({reinterpret_cast<const char*>(&mine), sizeof mine});
    std::vector<CheckpointPiece> pieces(bytes.size() / sizeof mine);
    std::memcpy(pieces.data(), bytes.data(), pieces.size() * sizeof mine);
    if (process_rank() == 0)
      write_checkpoint_index(scene_.output.dir, st, scene_.settings, flow_.state_for(st.step), pieces);
    return path;
  }

  // Several processes write a frame, its contacts, stress and fields in pieces (one each, and an
  // index), gathering no particle; the outputs that need every particle in one place (probes,
  // trajectory) gather them on the first process.
  void frame(bool files) {
    DemSystem& sys = *sys_;
    const OutputSettings& out = scene_.output;
    const std::string& dir = out.dir;
    const bool in_parts = halo_ != nullptr;
    const bool root = process_rank() == 0;
    const PeriodicAxes periodic = PeriodicAxes::of(scene_.settings);
    const bool pieces = files && in_parts;
    const bool fields_wanted = out.fields.cell > 0;
    // One process's contacts, stress and fields come from all its contacts.
    const bool contact_files = files && !in_parts && (out.contacts || out.stress || fields_wanted);
    const bool want_records = !planes_.empty() || contact_files;
    const bool whole = !in_parts || !scene_.probes.empty() || (files && !out.trajectory.empty());
    const DemSystem::State state = whole ? sys.state() : DemSystem::State{};  // collective: every process calls it
    const DemStats now = sys.stats();
    std::vector<ContactRecord> records;
    // The pairs across processes with their partners' velocities now.
    if (want_records || (pieces && (out.contacts || out.stress || fields_wanted))) sys.refresh_ghosts();
    if (want_records) records = sys.contact_records(!contact_files);  // collective too; for wall loads alone, the wall contacts
    if (pieces) {
      const DemSystem::State mine = sys.owned_particles();
      const ContactFields stress = out.stress ? contact_fields(mine, sys.owned_particle_contacts(), periodic) : ContactFields{};
      write_particles_piece(dir, mine, process_rank(), out.format, out.stress ? &stress : nullptr);
      const std::vector<ContactRecord> own_rows = out.contacts || fields_wanted ? sys.local_contact_records()
                                                                                : std::vector<ContactRecord>{};
      if (out.contacts) write_contacts_piece(dir, sys.step_count(), sys.particles(), own_rows, process_rank(), out.format);
      CoarseGrainedFields grid;
      if (fields_wanted) {
        grid = coarse_grain_piece(sys, *halo_, mine, own_rows, scene_.settings.domain, out.fields);  // collective
        write_fields_piece(dir, sys.step_count(), grid, process_rank(), out.format);
      }
      // Every piece is in place before an index names it.
      const GridPiece part{grid.first, grid.dims};
      const std::vector<char> bytes = halo_->gather({reinterpret_cast<const char*>(&part), sizeof part});
      if (root) {
        series_->add(sys.time(), write_particles_pvtp(dir, sys.step_count(), process_count(), out.format, out.stress));
        if (out.contacts) contacts_->add(sys.time(), write_contacts_pvtp(dir, sys.step_count(), process_count(), out.format));
        if (fields_wanted) {
          std::vector<GridPiece> parts(bytes.size() / sizeof part);
          std::memcpy(parts.data(), bytes.data(), parts.size() * sizeof part);
          fields_->add(sys.time(), write_fields_pvti(dir, sys.step_count(), grid, parts, out.format));
        }
      }
    }
    if (!root) return;
    if (files && !in_parts) {
      if (out.contacts) contacts_->add(sys.time(), write_contacts(dir, state, records, out.format));
      if (fields_wanted)
        fields_->add(sys.time(), write_fields_vti(dir, state.step, coarse_grain(state, records, scene_.settings.domain, out.fields, periodic),
                                                  out.format));
      const ContactFields stress = out.stress ? contact_fields(state, records, periodic) : ContactFields{};
      series_->add(sys.time(), write_particles_vtp(dir, state, out.stress ? &stress : nullptr, out.format));
    }
    stats_->write(now, sys.step_count(), sys.time(),
                  extra_.with(probes_(probe_input(state.particles, sys.settings().gravity)), planes_, records, flow_.flow()));
    if (files) trajectory_->write(state);
  }

  std::size_t n_;
  std::unique_ptr<Halo> halo_;
  std::unique_ptr<DemSystem> sys_;
  FlowRun flow_;
  EventRun events_;
  const PlaneLoads planes_;
  std::optional<PvdSeries> series_, contacts_, fields_;
  std::optional<StatsCsv> stats_;
  std::optional<TrajectoryCsv> trajectory_;
  ProbeValues probes_{scene_.probes};
  ExtraColumns extra_;
  std::optional<OwnParts> parts_;
  std::optional<TimeLoop<OwnParts>> pieces_;  // several processes
  std::optional<TimeLoop<DemSystem>> whole_;  // one
};

}  // namespace

const SimulationKind kSphereKind{"spheres", [](const Scene& s) { return s.model.kind == ModelKind::kDem && !s.is_world() && !s.is_mesh(); },
                                 true, [](Scene scene, const RunOptions& o, std::unique_ptr<Halo> halo) -> std::unique_ptr<Simulation> {
                                   return std::make_unique<SphereRun>(std::move(scene), o, std::move(halo));
                                 }};

}  // namespace cascade::run_detail
