// The run of spheres with mesh bodies (or mesh walls), or spheres in a fluid: a World. Frames:
// particles_NNNNNN.vtp (spheres, particles.pvd), bodies_NNNNNN.vtp (bodies.pvd) and
// fluid_NNNNNN.vtp (the fluid, fluid.pvd), fire_NNNNNN.vtp (fire or the vortons' passive
// particles, fire.pvd), vortons_NNNNNN.vtp (vortons.pvd); stats.csv sums the groups (fire and
// vortons, massless effects, not).
#include <cstdio>
#include <memory>

#include "cascade/world/world.hpp"
#include "cascade/io/coarse_grain.hpp"
#include "cascade/io/contact_output.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/io/model_output.hpp"
#include "cascade/world/world.hpp"
#include "kinds.hpp"
#include "run_hooks.hpp"
#include "run_support.hpp"

namespace cascade::run_detail {

namespace {

class WorldRun final : public LoopedRun<World> {
 public:
  WorldRun(Scene scene, const RunOptions& o)
      : LoopedRun(std::move(scene)),
        n_(scene_.particles.size() + scene_.mesh.bodies.size() + (scene_.fluid ? scene_.fluid->particles.size() : 0) +
           (scene_.spring_mass ? scene_.spring_mass->particles.size() : 0)),
        flow_(scene_, n_),
        events_(scene_),
        planes_(scene_) {
    const std::size_t spheres_at_start = scene_.particles.size();
    world_ = built(scene_, [&] {
      return std::make_unique<World>(WorldDef{scene_.settings, std::move(scene_.particles), scene_.mesh.settings,
                                              std::move(scene_.mesh.shapes), std::move(scene_.mesh.bodies),
                                              std::move(scene_.fluid), std::move(scene_.spring_mass),
                                              std::move(scene_.fire), std::move(scene_.vortex)});
    });
    World& world = *world_;
    const std::string& dir = scene_.output.dir;
    if (resuming(o)) {
      FlowState counters;
      World::State state = read_world_checkpoint(o.resume, world, &counters);
      check_count(state.spheres.particles.size(), spheres_at_start, flow_, o.resume);
      events_.replay_before(world, state.spheres.step);
      world.restore(std::move(state));
      flow_.restore(std::move(counters));
    }
    write_walls_vtp(dir, scene_.settings, scene_.output.format);
    spheres_.emplace(dir), bodies_.emplace(dir, "bodies.pvd"), contacts_.emplace(dir, "contacts.pvd"),
        fields_.emplace(dir, "fields.pvd");
    if (world.fluid_particles()) fluid_.emplace(dir, "fluid.pvd");
    if (world.fire() || (world.vortex() && world.vortex()->passive())) fire_.emplace(dir, "fire.pvd");
    if (world.vortex()) vortons_.emplace(dir, "vortons.pvd");
    if (resuming(o)) continue_outputs(dir, world.step_count(), {&*spheres_, &*bodies_, &*contacts_, &*fields_});
    if (resuming(o) && fluid_) fluid_->continue_from(world.step_count());
    if (resuming(o) && fire_) fire_->continue_from(world.step_count());
    if (resuming(o) && vortons_) vortons_->continue_from(world.step_count());
    loads_.emplace(scene_.mesh, world.bodies(), models::probe_columns(scene_.probes), scene_.output.energy ? &world : nullptr);
    extra_.names = loads_->columns();
    for (const std::string& c : planes_.columns()) extra_.names.push_back(c);
    for (const std::string& c : flow_.flow().columns()) extra_.names.push_back(c);
    stats_.emplace(dir, resuming(o), extra_.names, scene_.output.energy);
    trajectory_.emplace(dir, scene_.output.trajectory, resuming(o));
    const Boundaries between = both(events_.boundaries(world), flow_.boundaries(
        world, [this](const Particles& added) { world_->add_spheres(added); },
        [this](std::span<const std::uint32_t> ids) { world_->remove_spheres(ids); }));
    loop_.emplace(
        world, scene_, resuming(o), n_, scene_.settings.dt,
        world.fluid_particles() ? "particles (spheres and fluid)" : "particles (spheres and mesh bodies)",
        [this](bool files) { frame(files); },
        [this](const World::State& st) {
          return write_world_checkpoint(scene_.output.dir, st, *world_, flow_.state_for(st.spheres.step));
        },
        0.15, between, o.quiet);
  }
  [[nodiscard]] const char* kind() const override { return "world"; }
  [[nodiscard]] std::uint64_t step_count() const override { return world_->step_count(); }
  [[nodiscard]] double time() const override { return world_->time(); }
  [[nodiscard]] double dt() const override { return scene_.settings.dt; }
  void set_gravity(const Vec3& g) override { world_->set_gravity(g); }
  [[nodiscard]] Vec3 gravity() const override { return world_->spheres().settings().gravity; }
  void set_velocities(std::span<const std::uint32_t> ids, std::span<const double> v) override {
    world_->set_sphere_velocities(ids, v);
  }
  void set_positions(std::span<const std::uint32_t> ids, std::span<const double> x) override {
    world_->set_sphere_positions(ids, x);
  }
  void retain_replaced_storage(bool on) override { world_->retain_replaced_sphere_storage(on); }
  [[nodiscard]] const DemSystem* spheres() const override { return &world_->spheres(); }
  [[nodiscard]] const MeshSystem* bodies() const override { return &world_->bodies(); }
  [[nodiscard]] const World* world() const override { return world_.get(); }
  /// The fluid's particles, where the spheres are in one (Python's world.particles).
  [[nodiscard]] const models::ParticleSet* model_particles() const override {
    return world_->fluid_particles();
  }
  void finish(const RunResult& r) override {
    if (r.status == 0) loop_->finish();
    const World& world = *world_;
    const DemStats st = world.stats();
    // (fire particles come and go: their count now)
    print_rate(world.step_count(), world.time(), r,
               (flow_.empty() ? n_ : world.spheres().particles().size() + world.bodies().bodies().size()) +
                   (world.fire() ? world.fire()->particles().size() : 0));
    std::printf("contacts %zu (sphere-body %zu), max overlap %.3g m, neighbour-list rebuilds %llu\n", st.contacts,
                world.coupling().stats().contacts, st.max_overlap,
                static_cast<unsigned long long>(world.spheres().rebuilds()));
    print_energies(st.kinetic, st.rotational, st.potential, st.elastic,
                   scene_.output.energy ? std::optional<double>(st.dissipated) : std::nullopt);
  }

 private:
  void frame(bool files) {
    World& world = *world_;
    const std::string& dir = scene_.output.dir;
    const OutputSettings& out = scene_.output;
    const DemSystem::State state = world.spheres().state();
    std::vector<ContactRecord> records;
    if (!files) {
      if (!planes_.empty()) records = world.spheres().contact_records();  // the planes' loads
    } else if (out.contacts || out.stress || out.fields.cell > 0 || !planes_.empty()) {
      records = world.spheres().contact_records();
      for (const ContactRecord& c : body_contact_records(world.coupling().contacts(), world.bodies().bodies()))
        records.push_back(c);
      if (out.contacts) contacts_->add(world.time(), write_contacts(dir, state, records, scene_.output.format));
      if (out.fields.cell > 0)
        fields_->add(world.time(),
                     write_fields_vti(dir, state.step, coarse_grain(state, records, scene_.settings.domain, out.fields, PeriodicAxes::of(scene_.settings)), scene_.output.format));
      if (out.stress) {
        const ContactFields fields = contact_fields(state, records, PeriodicAxes::of(scene_.settings));
        spheres_->add(world.time(), write_particles_vtp(dir, state, &fields, scene_.output.format));
      } else {
        spheres_->add(world.time(), write_particles_vtp(dir, state, nullptr, scene_.output.format));
      }
    } else {
      spheres_->add(world.time(), write_particles_vtp(dir, state, nullptr, scene_.output.format));
    }
    if (files && world.bodies().bodies().size() > 0)
      bodies_->add(world.time(), write_mesh_particles_vtp(dir, world.bodies(), "bodies", scene_.output.format));
    if (files && world.fluid()) fluid_->add(world.time(), write_model_vtp(dir, *world.fluid(), "fluid", scene_.output.format));
    if (files && world.spring_mass()) fluid_->add(world.time(), write_model_vtp(dir, *world.spring_mass(), "fluid", scene_.output.format));
    if (files && world.fire()) fire_->add(world.time(), write_model_vtp(dir, *world.fire(), "fire", scene_.output.format));
    if (files && world.vortex()) {
      vortons_->add(world.time(), write_model_vtp(dir, *world.vortex(), "vortons", scene_.output.format));
      if (world.vortex()->passive()) fire_->add(world.time(), write_model_vtp(dir, *world.vortex()->passive(), "fire", scene_.output.format));
    }
    stats_->write(world.stats(), world.step_count(), world.time(),
                  extra_.with((*loads_)(world.bodies(), probes_(probe_input(state.particles, state.gravity))), planes_,
                              records, flow_.flow()));
    if (files) trajectory_->write(state);
  }

  std::size_t n_;
  std::unique_ptr<World> world_;
  FlowRun flow_;
  EventRun events_;
  const PlaneLoads planes_;
  std::optional<PvdSeries> spheres_, bodies_, contacts_, fields_, fluid_, fire_, vortons_;
  std::optional<WallLoads> loads_;
  ExtraColumns extra_;
  std::optional<StatsCsv> stats_;
  std::optional<TrajectoryCsv> trajectory_;
  ProbeValues probes_{scene_.probes};
};

}  // namespace

const SimulationKind kWorldKind{"world", [](const Scene& s) { return s.model.kind == ModelKind::kDem && s.is_world(); },
                                false, [](Scene scene, const RunOptions& o, std::unique_ptr<Halo>) -> std::unique_ptr<Simulation> {
                                  return std::make_unique<WorldRun>(std::move(scene), o);
                                }};

}  // namespace cascade::run_detail
