// The runs of seed 000's particle models: SPH and spring-mass water and soft bodies, fire
// particles, vortons (with passive fire particles).
#include <cstdio>
#include <memory>

#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/io/model_output.hpp"
#include "cascade/models/fire.hpp"
#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"
#include "cascade/models/vortex.hpp"
#include "kinds.hpp"
#include "run_support.hpp"

namespace cascade::run_detail {

namespace {

// What every model's run shares: its system, the particles.pvd series and stats.csv.
template <class System>
class ModelRun : public LoopedRun<System> {
 public:
  [[nodiscard]] std::uint64_t step_count() const override { return sys_->step_count(); }
  [[nodiscard]] double time() const override { return sys_->time(); }
  [[nodiscard]] double dt() const override { return sys_->settings().dt; }
  void set_gravity(const Vec3&) override {
    throw Error(this->scene_.source + ": gravity cannot change during a run of this model (" + this->kind() + ")");
  }
  void set_velocities(std::span<const std::uint32_t>, std::span<const double>) override {
    throw Error(this->scene_.source + ": this scene has no spheres whose velocities could be set");
  }
  [[nodiscard]] Vec3 gravity() const override { return sys_->settings().gravity; }
  [[nodiscard]] const models::ParticleSet* model_particles() const override { return &sys_->particles(); }

 protected:
  using LoopedRun<System>::LoopedRun;
  // The outputs, once the system is built and restored.
  void open_outputs(bool resuming, std::initializer_list<PvdSeries*> more = {}) {
    series_.emplace(this->scene_.output.dir);
    if (resuming) {
      continue_outputs(this->scene_.output.dir, sys_->step_count(), {&*series_});
      for (PvdSeries* s : more) s->continue_from(sys_->step_count());
    }
    stats_.emplace(this->scene_.output.dir, resuming, *sys_, models::probe_columns(this->scene_.probes));
  }
  void row() { stats_->write(*sys_, probes_(probe_input(sys_->particles(), sys_->mass(), sys_->settings().gravity))); }
  // The frame of a model whose particles are the frame: particles.pvd and a stats.csv row.
  void frame(bool files) {
    if (files) series_->add(sys_->time(), write_model_vtp(this->scene_.output.dir, *sys_, "particles", this->scene_.output.format));
    row();
  }

  std::unique_ptr<System> sys_;
  std::optional<PvdSeries> series_;
  std::optional<ModelStatsCsv> stats_;
  ProbeValues probes_{this->scene_.probes};
};

class VortexRun final : public ModelRun<models::VortexSystem> {
 public:
  VortexRun(Scene scene, const RunOptions& o) : ModelRun(std::move(scene)), count_(scene_.model.vortons.size()) {
    const std::size_t count = count_;
    const std::size_t emitters = scene_.model.vortex.passive.emitters.size();
    sys_ = built(scene_, [&] { return std::make_unique<models::VortexSystem>(scene_.model.vortex, std::move(scene_.model.vortons)); });
    if (resuming(o)) sys_->restore(read_vortex_checkpoint(o.resume, count, emitters));
    // With passive fire particles, particles.pvd shows them (what one wants to see and render)
    // and vortons.pvd the vortons.
    vortons_.emplace(scene_.output.dir, "vortons.pvd");
    open_outputs(resuming(o), {&*vortons_});
    loop_.emplace(
        *sys_, scene_, resuming(o), count, sys_->settings().dt, "vortons",
        [this](bool files) {
          const std::string& dir = scene_.output.dir;
          if (files && sys_->passive()) {
            series_->add(sys_->time(), write_model_vtp(dir, *sys_->passive(), "particles", scene_.output.format));
            vortons_->add(sys_->time(), write_model_vtp(dir, *sys_, "vortons", scene_.output.format));
          } else if (files) {
            series_->add(sys_->time(), write_model_vtp(dir, *sys_, "particles", scene_.output.format));
          }
          row();
        },
        [this](const models::VortexSystem::State& st) { return write_vortex_checkpoint(scene_.output.dir, st); }, 0.35, Boundaries{},
        o.quiet);
  }
  [[nodiscard]] const char* kind() const override { return "vortex"; }
  void finish(const RunResult& r) override {
    if (r.status == 0) loop_->finish();
    print_rate(sys_->step_count(), sys_->time(), r, count_);
    const Vec3 a = sys_->total_strength();
    std::printf("grid cell %.4g m; total strength (%.6g, %.6g, %.6g) m^3/s\n", sys_->cell_edge(), a[0], a[1], a[2]);
    if (sys_->passive())
      std::printf("%zu passive fire particles alive, %llu emitted\n", sys_->passive()->particles().size(),
                  static_cast<unsigned long long>(sys_->passive()->stats().emitted));
  }

 private:
  std::size_t count_;
  std::optional<PvdSeries> vortons_;
};

class FireRun final : public ModelRun<models::FireSystem> {
 public:
  FireRun(Scene scene, const RunOptions& o) : ModelRun(std::move(scene)) {
    sys_ = built(scene_, [&] { return std::make_unique<models::FireSystem>(scene_.model.fire); });
    if (resuming(o)) sys_->restore(read_fire_checkpoint(o.resume, sys_->settings().emitters.size()));
    if (scene_.device == Device::gpu) sys_->set_step_backend(gpu::make_fire_backend());  // (make_simulation checked it can)
    open_outputs(resuming(o));
    loop_.emplace(
        *sys_, scene_, resuming(o), sys_->settings().emitters.size(), sys_->settings().dt, "fire emitters",
        [this](bool files) { frame(files); },
        [this](const models::FireSystem::State& st) { return write_fire_checkpoint(scene_.output.dir, st); }, 1.0, Boundaries{},
        o.quiet);
  }
  [[nodiscard]] const char* kind() const override { return "fire"; }
  void finish(const RunResult& r) override {
    if (r.status == 0) loop_->finish();
    const models::FireStats st = sys_->stats();
    print_rate(sys_->step_count(), sys_->time(), r, st.alive);
    std::printf("%zu particles alive, %llu emitted; temperature mean %.4g K, max %.4g K\n", st.alive,
                static_cast<unsigned long long>(st.emitted), st.mean_temperature, st.max_temperature);
  }
};

class SphRun final : public ModelRun<models::SphSystem> {
 public:
  SphRun(Scene scene, const RunOptions& o) : ModelRun(std::move(scene)), n_(scene_.model.particles.size()) {
    sys_ = built(scene_, [&] { return std::make_unique<models::SphSystem>(scene_.model.sph, std::move(scene_.model.particles)); });
    if (resuming(o)) sys_->restore(read_model_checkpoint(o.resume, n_, true));
    if (scene_.device == Device::gpu) sys_->set_step_backend(gpu::make_sph_backend());  // (make_simulation checked it can)
    open_outputs(resuming(o));
    const std::string& dir = scene_.output.dir;
    write_walls_vtp(dir, sys_->settings().walls, sys_->settings().domain.box, scene_.output.format);
    write_boundary_vtp(dir, *sys_, scene_.output.format);
    loop_.emplace(
        *sys_, scene_, resuming(o), n_, sys_->settings().dt, "SPH particles", [this](bool files) { frame(files); },
        [this](const models::ModelState& st) { return write_model_checkpoint(scene_.output.dir, st, true); }, 0.3, Boundaries{},
        o.quiet);
  }
  [[nodiscard]] const char* kind() const override { return "sph"; }
  void finish(const RunResult& r) override {
    if (r.status == 0) loop_->finish();
    const models::SphStats st = sys_->stats();
    print_rate(sys_->step_count(), sys_->time(), r, n_);
    std::printf("%zu boundary particles, sound speed %.4g m/s, kernel width %.4g m; density error max %.3g, mean %.3g\n",
                sys_->boundary().size(), sys_->sound_speed(), sys_->kernel_width(), st.max_density_error,
                st.mean_density_error);
    std::printf("energy [J]: kinetic %.6g, potential %.6g, total %.6g\n", st.energy.kinetic, st.energy.potential,
                st.energy.kinetic + st.energy.potential);
  }

 private:
  std::size_t n_;
};

class SpringMassRun final : public ModelRun<models::SpringMassSystem> {
 public:
  SpringMassRun(Scene scene, const RunOptions& o) : ModelRun(std::move(scene)), n_(scene_.model.particles.size()) {
    sys_ = built(scene_, [&] {
      return std::make_unique<models::SpringMassSystem>(scene_.model.spring_mass, std::move(scene_.model.particles),
                                                        std::move(scene_.model.bonds));
    });
    if (resuming(o)) sys_->restore(read_model_checkpoint(o.resume, n_, false));
    if (scene_.device == Device::gpu) sys_->set_step_backend(gpu::make_spring_mass_backend());  // (make_simulation checked it can)
    open_outputs(resuming(o));
    const std::string& dir = scene_.output.dir;
    write_walls_vtp(dir, sys_->settings().walls, sys_->settings().domain.box, scene_.output.format);
    loop_.emplace(
        *sys_, scene_, resuming(o), n_, sys_->settings().dt, "spring-mass particles",
        [this](bool files) { frame(files); },
        [this](const models::ModelState& st) { return write_model_checkpoint(scene_.output.dir, st, false); }, 0.15, Boundaries{},
        o.quiet);
  }
  [[nodiscard]] const char* kind() const override { return "spring-mass"; }
  void finish(const RunResult& r) override {
    if (r.status == 0) loop_->finish();
    const models::SpringMassStats st = sys_->stats();
    print_rate(sys_->step_count(), sys_->time(), r, n_);
    std::printf("contacts %zu, max overlap %.3g m\n", st.contacts, st.max_overlap);
    print_energies(st.energy.kinetic, 0, st.energy.potential, st.elastic);
  }

 private:
  std::size_t n_;
};

template <class Run>
std::unique_ptr<Simulation> make(Scene scene, const RunOptions& o, std::unique_ptr<Halo>) {
  return std::make_unique<Run>(std::move(scene), o);
}

}  // namespace

const SimulationKind kVortexKind{"vortex", [](const Scene& s) { return s.model.kind == ModelKind::kVortex; }, false,
                                 make<VortexRun>};
const SimulationKind kFireKind{"fire", [](const Scene& s) { return s.model.kind == ModelKind::kFire; }, false,
                               make<FireRun>};
const SimulationKind kSphKind{"sph", [](const Scene& s) { return s.model.kind == ModelKind::kSph; }, false,
                              make<SphRun>};
const SimulationKind kSpringMassKind{"spring-mass", [](const Scene& s) { return s.model.kind == ModelKind::kSpringMass; },
                                     false, make<SpringMassRun>};

}  // namespace cascade::run_detail
