// The run of a scene of triangulated particles alone: a MeshSystem, with the contact-detection
// time split in the summary.
#include <cstdio>
#include <memory>

#include "cascade/dem/mesh_system.hpp"
#include "cascade/io/dem_output.hpp"
#include "kinds.hpp"
#include "run_hooks.hpp"
#include "run_support.hpp"

namespace cascade::run_detail {

namespace {

class MeshRun final : public LoopedRun<MeshSystem> {
 public:
  MeshRun(Scene scene, const RunOptions& o) : LoopedRun(std::move(scene)), n_(scene_.mesh.bodies.size()), events_(scene_) {
    sys_ = built(scene_, [&] {
      return std::make_unique<MeshSystem>(scene_.mesh.settings, std::move(scene_.mesh.shapes), std::move(scene_.mesh.bodies));
    });
    MeshSystem& sys = *sys_;
    const std::string& dir = scene_.output.dir;
    if (resuming(o)) {
      MeshSystem::State state = read_mesh_checkpoint(o.resume, sys);
      events_.replay_before(sys, state.step);
      sys.restore(std::move(state));
    }
    write_walls_vtp(dir, scene_.mesh.settings.walls, scene_.mesh.settings.domain, scene_.output.format);
    series_.emplace(dir);
    if (resuming(o)) continue_outputs(dir, sys.step_count(), {&*series_});
    loads_.emplace(scene_.mesh, sys, models::probe_columns(scene_.probes));
    stats_.emplace(dir, resuming(o), loads_->columns(), scene_.output.energy);
    trajectory_.emplace(dir, scene_.output.trajectory, resuming(o));
    loop_.emplace(
        sys, scene_, resuming(o), n_, scene_.mesh.settings.dt, "mesh bodies",
        [this](bool files) {
          if (files) series_->add(sys_->time(), write_mesh_particles_vtp(scene_.output.dir, *sys_, "particles", scene_.output.format));
          stats_->write(*sys_, (*loads_)(*sys_, probes_(probe_input(sys_->bodies(), sys_->settings().gravity))));
          if (files) trajectory_->write(*sys_);
        },
        [this](const MeshSystem::State& st) { return write_mesh_checkpoint(scene_.output.dir, st, *sys_); }, 0.15,
        events_.boundaries(sys), o.quiet);
  }
  void set_velocities(std::span<const std::uint32_t>, std::span<const double>) override {
    throw Error(this->scene_.source + ": this scene has no spheres whose velocities could be set");
  }
  [[nodiscard]] const char* kind() const override { return "mesh"; }
  [[nodiscard]] std::uint64_t step_count() const override { return sys_->step_count(); }
  [[nodiscard]] double time() const override { return sys_->time(); }
  [[nodiscard]] double dt() const override { return sys_->settings().dt; }
  void set_gravity(const Vec3& g) override { sys_->set_gravity(g); }
  [[nodiscard]] Vec3 gravity() const override { return sys_->settings().gravity; }
  [[nodiscard]] const MeshSystem* bodies() const override { return sys_.get(); }
  void finish(const RunResult& r) override {
    if (r.status == 0) loop_->finish();
    const MeshStats st = sys_->stats();
    const MeshTimings& t = sys_->timings();
    print_rate(sys_->step_count(), sys_->time(), r, n_);
    std::printf("contacts %zu, max overlap %.3g m; contact detection: broad phase %.3f s, pre-check %.3f s, "
                "triangles %.3f s (%llu triangle pairs)\n", st.contacts, st.max_overlap, t.broad_phase, t.pre_check,
                t.triangles, static_cast<unsigned long long>(t.triangle_pairs));
    print_energies(st.kinetic, st.rotational, st.potential, st.elastic,
                   scene_.output.energy ? std::optional<double>(st.dissipated) : std::nullopt);
  }

 private:
  std::size_t n_;
  std::unique_ptr<MeshSystem> sys_;
  EventRun events_;
  std::optional<PvdSeries> series_;
  std::optional<WallLoads> loads_;
  std::optional<StatsCsv> stats_;
  std::optional<TrajectoryCsv> trajectory_;
  ProbeValues probes_{scene_.probes};
};

}  // namespace

const SimulationKind kMeshKind{"mesh", [](const Scene& s) { return s.model.kind == ModelKind::kDem && s.is_mesh(); },
                               false, [](Scene scene, const RunOptions& o, std::unique_ptr<Halo>) -> std::unique_ptr<Simulation> {
                                 return std::make_unique<MeshRun>(std::move(scene), o);
                               }};

}  // namespace cascade::run_detail
