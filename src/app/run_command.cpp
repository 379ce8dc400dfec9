// `cascade run [SCENE.toml] [--out DIR] [--threads N] [--steps N] [--resume CHECKPOINT]`
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/io/model_output.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/parallel/processes.hpp"
#include "commands.hpp"
#include "default_scene.hpp"
#include "render_frames.hpp"
#include "run_hooks.hpp"
#include "time_loop.hpp"

namespace cascade::app {

namespace {

struct RunOptions {
  std::string scene;
  std::string out;
  int threads = 0;
  std::optional<std::uint64_t> steps;
  std::string resume;
};

// `dissipated`: the energy ledger's, when the scene keeps it ([output] energy).
void print_energies(double kinetic, double rotational, double potential, double elastic,
                    std::optional<double> dissipated = std::nullopt) {
  std::printf("energy [J]: kinetic %.6g, rotational %.6g, potential %.6g, elastic %.6g, total %.6g", kinetic,
              rotational, potential, elastic, kinetic + rotational + potential + elastic);
  if (dissipated) std::printf("; dissipated since the start %.6g", *dissipated);
  std::printf("\n");
}

void print_rate(std::uint64_t steps, double time, const LoopResult& r, std::size_t n) {
  std::printf("steps %llu, simulated time %.6g s, wall time %.3f s, %.3g particle-steps/s\n",
              static_cast<unsigned long long>(steps), time, r.wall,
              r.wall > 0 ? double(r.steps_done) * double(n) / r.wall : 0.0);
}

// The probes' values for the current state (empty without probes).
models::ProbeInput probe_input(const Particles& p, const Vec3& g) {
  return {p.size(), p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(), p.inv_mass.data(), 0, g};
}
models::ProbeInput probe_input(const RigidBodies& b, const Vec3& g) {
  return {b.size(), b.x.data(), b.y.data(), b.z.data(), b.vx.data(), b.vy.data(), b.vz.data(), b.inv_mass.data(), 0, g};
}
models::ProbeInput probe_input(const models::ParticleSet& p, double mass, const Vec3& g) {
  return {p.size(), p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(), nullptr, mass, g};
}
class ProbeValues {
 public:
  explicit ProbeValues(const std::vector<models::Probe>& probes) : probes_(probes) {}
  std::span<const double> operator()(const models::ProbeInput& in) {
    values_.clear();
    models::evaluate_probes(probes_, in, values_);
    return values_;
  }

 private:
  const std::vector<models::Probe>& probes_;
  std::vector<double> values_;
};

// Resuming into the folder of the run that wrote the checkpoint continues its output: the CSV
// rows and the frames of the series after the checkpoint's step are dropped (the resumed run
// writes them again), the rest kept.
void continue_outputs(const std::string& dir, std::uint64_t step, std::initializer_list<PvdSeries*> series) {
  trim_outputs_after(dir, step);
  for (PvdSeries* s : series) s->continue_from(step);
}

// A scene of one of seed 000's particle models: SPH or spring-mass water and soft bodies.
int run_model(Scene& scene, const RunOptions& o) {
  const std::string& dir = scene.output.dir;
  const bool sph = scene.model.kind == ModelKind::kSph;
  const std::size_t n = scene.model.particles.size();
  const bool resuming = !o.resume.empty();
  ProbeValues probes(scene.probes);

  PvdSeries series(dir);
  auto build = [&](auto make) {
    try {
      return make();
    } catch (const Error& e) {
      throw Error(scene.source + ": " + e.what());
    }
  };
  if (scene.model.kind == ModelKind::kVortex) {
    const std::size_t count = scene.model.vortons.size();
    const std::size_t emitters = scene.model.vortex.passive.emitters.size();
    auto sys_ptr = build([&] { return std::make_unique<models::VortexSystem>(scene.model.vortex, std::move(scene.model.vortons)); });
    models::VortexSystem& sys = *sys_ptr;
    if (resuming) sys.restore(read_vortex_checkpoint(o.resume, count, emitters));
    // With passive fire particles, particles.pvd shows them (what one wants to see and render)
    // and vortons.pvd the vortons.
    PvdSeries vortons(dir, "vortons.pvd");
    if (resuming) continue_outputs(dir, sys.step_count(), {&series, &vortons});
    ModelStatsCsv stats(dir, resuming, sys, models::probe_columns(scene.probes));
    const LoopResult r = time_loop(
        sys, scene, resuming, count, sys.settings().dt, "vortons",
        [&](bool files) {
          if (files && sys.passive()) {
            series.add(sys.time(), write_model_vtp(dir, *sys.passive()));
            vortons.add(sys.time(), write_model_vtp(dir, sys, "vortons"));
          } else if (files) {
            series.add(sys.time(), write_model_vtp(dir, sys));
          }
          stats.write(sys, probes(probe_input(sys.particles(), sys.mass(), sys.settings().gravity)));
        },
        [&](const models::VortexSystem::State& st) { return write_vortex_checkpoint(dir, st); },
        0.35);
    print_rate(sys.step_count(), sys.time(), r, count);
    const Vec3 a = sys.total_strength();
    std::printf("grid cell %.4g m; total strength (%.6g, %.6g, %.6g) m^3/s\n", sys.cell_edge(), a[0], a[1], a[2]);
    if (sys.passive())
      std::printf("%zu passive fire particles alive, %llu emitted\n", sys.passive()->particles().size(),
                  static_cast<unsigned long long>(sys.passive()->stats().emitted));
    return r.status;
  }
  if (scene.model.kind == ModelKind::kFire) {
    auto sys_ptr = build([&] { return std::make_unique<models::FireSystem>(scene.model.fire); });
    models::FireSystem& sys = *sys_ptr;
    if (resuming) sys.restore(read_fire_checkpoint(o.resume, sys.settings().emitters.size()));
    if (resuming) continue_outputs(dir, sys.step_count(), {&series});
    ModelStatsCsv stats(dir, resuming, sys, models::probe_columns(scene.probes));
    const LoopResult r = time_loop(
        sys, scene, resuming, sys.settings().emitters.size(), sys.settings().dt, "fire emitters",
        [&](bool files) {
          if (files) series.add(sys.time(), write_model_vtp(dir, sys));
          stats.write(sys, probes(probe_input(sys.particles(), sys.mass(), sys.settings().gravity)));
        },
        [&](const models::FireSystem::State& st) { return write_fire_checkpoint(dir, st); }, 1.0);
    const models::FireStats st = sys.stats();
    print_rate(sys.step_count(), sys.time(), r, st.alive);
    std::printf("%zu particles alive, %llu emitted; temperature mean %.4g K, max %.4g K\n", st.alive,
                static_cast<unsigned long long>(st.emitted), st.mean_temperature, st.max_temperature);
    return r.status;
  }
  if (sph) {
    auto sys_ptr = build([&] { return std::make_unique<models::SphSystem>(scene.model.sph, std::move(scene.model.particles)); });
    models::SphSystem& sys = *sys_ptr;
    if (resuming) sys.restore(read_model_checkpoint(o.resume, n, true));
    if (resuming) continue_outputs(dir, sys.step_count(), {&series});
    write_walls_vtp(dir, sys.settings().walls, sys.settings().domain.box);
    write_boundary_vtp(dir, sys);
    ModelStatsCsv stats(dir, resuming, sys, models::probe_columns(scene.probes));
    const LoopResult r = time_loop(
        sys, scene, resuming, n, sys.settings().dt, "SPH particles",
        [&](bool files) {
          if (files) series.add(sys.time(), write_model_vtp(dir, sys));
          stats.write(sys, probes(probe_input(sys.particles(), sys.mass(), sys.settings().gravity)));
        },
        [&](const models::ModelState& st) { return write_model_checkpoint(dir, st, true); },
        0.3);
    const models::SphStats st = sys.stats();
    print_rate(sys.step_count(), sys.time(), r, n);
    std::printf("%zu boundary particles, sound speed %.4g m/s, kernel width %.4g m; density error max %.3g, mean %.3g\n",
                sys.boundary().size(), sys.sound_speed(), sys.kernel_width(), st.max_density_error, st.mean_density_error);
    std::printf("energy [J]: kinetic %.6g, potential %.6g, total %.6g\n", st.energy.kinetic, st.energy.potential,
                st.energy.kinetic + st.energy.potential);
    return r.status;
  }
  auto sys_ptr = build([&] {
    return std::make_unique<models::SpringMassSystem>(scene.model.spring_mass, std::move(scene.model.particles),
                                                      std::move(scene.model.bonds));
  });
  models::SpringMassSystem& sys = *sys_ptr;
  if (resuming) sys.restore(read_model_checkpoint(o.resume, n, false));
  if (resuming) continue_outputs(dir, sys.step_count(), {&series});
  write_walls_vtp(dir, sys.settings().walls, sys.settings().domain.box);
  ModelStatsCsv stats(dir, resuming, sys, models::probe_columns(scene.probes));
  const LoopResult r = time_loop(
      sys, scene, resuming, n, sys.settings().dt, "spring-mass particles",
      [&](bool files) {
        if (files) series.add(sys.time(), write_model_vtp(dir, sys));
        stats.write(sys, probes(probe_input(sys.particles(), sys.mass(), sys.settings().gravity)));
      },
      [&](const models::ModelState& st) { return write_model_checkpoint(dir, st, false); });
  const models::SpringMassStats st = sys.stats();
  print_rate(sys.step_count(), sys.time(), r, n);
  std::printf("contacts %zu, max overlap %.3g m\n", st.contacts, st.max_overlap);
  print_energies(st.energy.kinetic, 0, st.energy.potential, st.elastic);
  return r.status;
}

// A scene of triangulated particles: a MeshSystem, with the contact-detection time split in
// the summary.
int run_mesh(Scene& scene, const RunOptions& o) {
  const std::string& dir = scene.output.dir;
  std::unique_ptr<MeshSystem> system;
  const std::size_t n = scene.mesh.bodies.size();
  try {
    system = std::make_unique<MeshSystem>(scene.mesh.settings, std::move(scene.mesh.shapes), std::move(scene.mesh.bodies));
  } catch (const Error& e) {
    throw Error(scene.source + ": " + e.what());
  }
  MeshSystem& sys = *system;
  const bool resuming = !o.resume.empty();
  EventRun events(scene);
  if (resuming) {
    MeshSystem::State state = read_mesh_checkpoint(o.resume, sys);
    events.replay_before(sys, state.step);
    sys.restore(std::move(state));
  }
  write_walls_vtp(dir, scene.mesh.settings.walls, scene.mesh.settings.domain);
  PvdSeries series(dir);
  if (resuming) continue_outputs(dir, sys.step_count(), {&series});
  WallLoads loads(scene.mesh, sys, models::probe_columns(scene.probes));
  StatsCsv stats(dir, resuming, loads.columns(), scene.output.energy);
  TrajectoryCsv trajectory(dir, scene.output.trajectory, resuming);
  ProbeValues probes(scene.probes);
  const Boundaries between = events.boundaries(sys);
  const LoopResult r = time_loop(
      sys, scene, resuming, n, scene.mesh.settings.dt, "mesh bodies",
      [&](bool files) {
        if (files) series.add(sys.time(), write_mesh_particles_vtp(dir, sys));
        stats.write(sys, loads(sys, probes(probe_input(sys.bodies(), scene.mesh.settings.gravity))));
        if (files) trajectory.write(sys);
      },
      [&](const MeshSystem::State& st) { return write_mesh_checkpoint(dir, st, sys); }, 0.15, between);
  const MeshStats st = sys.stats();
  const MeshTimings& t = sys.timings();
  print_rate(sys.step_count(), sys.time(), r, n);
  std::printf("contacts %zu, max overlap %.3g m; contact detection: broad phase %.3f s, pre-check %.3f s, "
              "triangles %.3f s (%llu triangle pairs)\n", st.contacts, st.max_overlap, t.broad_phase, t.pre_check,
              t.triangles, static_cast<unsigned long long>(t.triangle_pairs));
  print_energies(st.kinetic, st.rotational, st.potential, st.elastic,
                 scene.output.energy ? std::optional<double>(st.dissipated) : std::nullopt);
  return r.status;
}

// Spheres with mesh bodies (or mesh walls): a World. Frames: particles_NNNNNN.vtp (spheres,
// particles.pvd) and bodies_NNNNNN.vtp (bodies.pvd); stats.csv sums both groups.
int run_world(Scene& scene, const RunOptions& o) {
  const std::string& dir = scene.output.dir;
  const std::size_t n = scene.particles.size() + scene.mesh.bodies.size();
  const std::size_t spheres_at_start = scene.particles.size();
  std::unique_ptr<World> system;
  try {
    system = std::make_unique<World>(WorldDef{scene.settings, std::move(scene.particles), scene.mesh.settings,
                                              std::move(scene.mesh.shapes), std::move(scene.mesh.bodies)});
  } catch (const Error& e) {
    throw Error(scene.source + ": " + e.what());
  }
  World& world = *system;
  const bool resuming = !o.resume.empty();
  FlowRun flow(scene, n);
  EventRun events(scene);
  if (resuming) {
    FlowState counters;
    World::State state = read_world_checkpoint(o.resume, world, &counters);
    check_count(state.spheres.particles.size(), spheres_at_start, flow, o.resume);
    events.replay_before(world, state.spheres.step);
    world.restore(std::move(state));
    flow.restore(std::move(counters));
  }
  write_walls_vtp(dir, scene.settings);
  PvdSeries spheres(dir), bodies(dir, "bodies.pvd"), contact_series(dir, "contacts.pvd"), field_series(dir, "fields.pvd");
  if (resuming) continue_outputs(dir, world.step_count(), {&spheres, &bodies, &contact_series, &field_series});
  WallLoads loads(scene.mesh, world.bodies(), models::probe_columns(scene.probes), scene.output.energy ? &world : nullptr);
  ExtraColumns extra{loads.columns(), {}};
  const PlaneLoads planes(scene);
  for (const std::string& c : planes.columns()) extra.names.push_back(c);
  for (const std::string& c : flow.flow().columns()) extra.names.push_back(c);
  StatsCsv stats(dir, resuming, extra.names, scene.output.energy);
  TrajectoryCsv trajectory(dir, scene.output.trajectory, resuming);
  ProbeValues probes(scene.probes);
  const Boundaries between = both(events.boundaries(world), flow.boundaries(
      world, [&](const Particles& added) { world.add_spheres(added); },
      [&](std::span<const std::uint32_t> ids) { world.remove_spheres(ids); }));
  const LoopResult r = time_loop(
      world, scene, resuming, n, scene.settings.dt, "particles (spheres and mesh bodies)",
      [&](bool files) {
        const DemSystem::State state = world.spheres().state();
        std::vector<ContactRecord> records;
        if (!files) {
          if (!planes.empty()) records = world.spheres().contact_records();  // the planes' loads
        } else if (scene.output.contacts || scene.output.stress || scene.output.fields.cell > 0 || !planes.empty()) {
          records = world.spheres().contact_records();
          for (const ContactRecord& c : body_contact_records(world.coupling().contacts(), world.bodies().bodies()))
            records.push_back(c);
          if (scene.output.contacts) contact_series.add(world.time(), write_contacts(dir, state, records));
          if (scene.output.fields.cell > 0)
            field_series.add(world.time(), write_fields_vti(dir, state.step, coarse_grain(state, records, scene.settings.domain,
                                                                                           scene.output.fields)));
          if (scene.output.stress) {
            const ContactFields fields = contact_fields(state, records);
            spheres.add(world.time(), write_particles_vtp(dir, state, &fields));
          } else {
            spheres.add(world.time(), write_particles_vtp(dir, state));
          }
        } else {
          spheres.add(world.time(), write_particles_vtp(dir, state));
        }
        if (files) bodies.add(world.time(), write_mesh_particles_vtp(dir, world.bodies(), "bodies"));
        stats.write(world.stats(), world.step_count(), world.time(),
                    extra.with(loads(world.bodies(), probes(probe_input(state.particles, scene.settings.gravity))), planes,
                               records, flow.flow()));
        if (files) trajectory.write(state);
      },
      [&](const World::State& st) { return write_world_checkpoint(dir, st, world, flow.state_for(st.spheres.step)); },
      0.15, between);
  const DemStats st = world.stats();
  print_rate(world.step_count(), world.time(), r, flow.empty() ? n : world.spheres().particles().size() + world.bodies().bodies().size());
  std::printf("contacts %zu (sphere-body %zu), max overlap %.3g m, neighbour-list rebuilds %llu\n", st.contacts,
              world.coupling().stats().contacts, st.max_overlap,
              static_cast<unsigned long long>(world.spheres().rebuilds()));
  print_energies(st.kinetic, st.rotational, st.potential, st.elastic,
                 scene.output.energy ? std::optional<double>(st.dissipated) : std::nullopt);
  return r.status;
}

// A scene's [render]: pictures of its frames once the run is over.
void render_after_run(const Scene& scene) {
  if (!scene.render.enabled) return;
  RenderOptions r;
  r.width = scene.render.width, r.height = scene.render.height;
  r.first = scene.render.all_frames ? 0 : -1;
  r.last = -1;
  r.style = scene.render.style;
  r.color = scene.render.color;
  if (scene.render.camera) {
    const auto& c = *scene.render.camera;
    render::Camera cam;
    cam.eye = {c[0], c[1], c[2]};
    cam.target = {c[3], c[4], c[5]};
    cam.fov_degrees = scene.render.fov_degrees;
    r.camera = cam;
  }
  const RenderSummary s = render_frames(scene.output.dir, r);
  std::printf("render: %zu picture(s), %.3f s per frame; last: %s\n", s.frames, s.frames ? s.seconds / double(s.frames) : 0.0,
              s.last_picture.c_str());
}

int run_scene(Scene& scene, const RunOptions& o, std::unique_ptr<Halo> halo);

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

int run(const RunOptions& o) {
  if (o.threads > 0) set_thread_count(o.threads);
  if (process_rank() != 0) std::freopen("/dev/null", "w", stdout);  // one summary, from the first process
  // With several processes each builds only the spheres of its sub-domain (docs/parallel.md).
  std::unique_ptr<Halo> halo;
  ShareOf share;
  if (process_count() > 1)
    share = [&halo](const Scene& s) -> std::optional<SceneShare> {
      if (s.model.kind != ModelKind::kDem) return std::nullopt;
      try {
        halo = make_halo(s.settings, s.parallel);
      } catch (const Error& e) {
        throw Error(s.source + ": " + e.what());
      }
      return SceneShare{[h = halo.get()](Vec3 x) { return h->owns(x[0], x[1], x[2]); }, halo->owned_box()};
    };
  Scene scene = o.scene.empty() ? parse_scene(kDefaultScene, "built-in default scene", ".", share)
                                : load_scene(o.scene, share);
  const int status = run_scene(scene, o, std::move(halo));
  if (status == 0 && process_rank() == 0) render_after_run(scene);
  return status;
}

int run_scene(Scene& scene, const RunOptions& o, std::unique_ptr<Halo> halo) {
  if (!o.out.empty()) scene.output.dir = o.out;
  if (o.steps) scene.steps = *o.steps;
  const std::string& dir = scene.output.dir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create the output directory (" + ec.message() + ")");
  if (process_count() > 1 && (scene.model.kind != ModelKind::kDem || scene.is_mesh()))
    throw Error(scene.source + ": only sphere DEM scenes run on several processes; start it without mpirun");
  if (scene.model.kind != ModelKind::kDem) return run_model(scene, o);
  if (scene.is_world()) return run_world(scene, o);
  if (scene.is_mesh()) return run_mesh(scene, o);

  // With several processes each holds the particles of its sub-domain (its share of the
  // scene, or all of them when the scene was built whole) and writes its piece of the output.
  const std::size_t n = scene.sphere_count;
  const bool root = process_rank() == 0;
  std::unique_ptr<DemSystem> system;
  try {
    if (!halo) halo = make_halo(scene.settings, scene.parallel);
    system = std::make_unique<DemSystem>(scene.settings, std::move(scene.particles), halo.get());
  } catch (const Error& e) {
    throw Error(scene.source + ": " + e.what());
  }
  DemSystem& sys = *system;
  if (const DemSystem::RestOverlap sink = sys.rest_overlap(); sink.fraction > 0.05 && root)
    std::fprintf(stderr,
                 "cascade run: warning: particle %u would sink %.3g %% of its radius into a rigid floor under its own "
                 "weight: are the materials' youngs_modulus [Pa] and density [kg/m^3] right?\n",
                 sink.id, 100.0 * sink.fraction);
  const bool resuming = !o.resume.empty();
  // Several processes write parallel checkpoints (a piece each and an index); any checkpoint
  // resumes on any process count.
  const bool in_parts = halo != nullptr;
  FlowRun flow(scene, n);
  EventRun events(scene);
  if (resuming) {
    FlowState counters;
    if (is_checkpoint_index(o.resume)) {
      constexpr double kInf = std::numeric_limits<double>::infinity();
      const Box everywhere{{-kInf, -kInf, -kInf}, {kInf, kInf, kInf}};
      DemSystem::LocalState state = read_checkpoint_pieces(
          o.resume, scene.settings, &counters,
          [&](Vec3 x) { return !halo || halo->owns(x[0], x[1], x[2]); }, halo ? halo->owned_box() : everywhere);
      check_count(state.total, n, flow, o.resume);
      events.replay_before(sys, state.step);
      sys.restore(std::move(state));
    } else {
      DemSystem::State state = read_checkpoint(o.resume, scene.settings, &counters);
      check_count(state.particles.size(), n, flow, o.resume);
      events.replay_before(sys, state.step);
      sys.restore(std::move(state));
    }
    flow.restore(std::move(counters));
  }
  std::optional<PvdSeries> series, contact_series, field_series;
  const PlaneLoads planes(scene);
  std::optional<StatsCsv> stats;
  std::optional<TrajectoryCsv> trajectory;
  if (root) {
    write_walls_vtp(dir, scene.settings);
    series.emplace(dir);
    contact_series.emplace(dir, "contacts.pvd");
    field_series.emplace(dir, "fields.pvd");
    if (resuming) continue_outputs(dir, sys.step_count(), {&*series, &*contact_series, &*field_series});
    std::vector<std::string> columns = models::probe_columns(scene.probes);
    for (const std::string& c : planes.columns()) columns.push_back(c);
    for (const std::string& c : flow.flow().columns()) columns.push_back(c);
    stats.emplace(dir, resuming, columns, scene.output.energy);
    trajectory.emplace(dir, scene.output.trajectory, resuming);
  }
  ProbeValues probes(scene.probes);
  ExtraColumns extra;
  const Boundaries between = both(events.boundaries(sys), flow.boundaries(
      sys, [&](const Particles& added) { sys.add_particles(added); },
      [&](std::span<const std::uint32_t> ids) { sys.remove_particles(ids); }));
  // Several processes write a frame in pieces (one each, and a .pvtp), gathering nothing; the
  // analysis outputs that need every particle in one place (probes, trajectory, contacts,
  // stress, fields) gather them on the first process.
  const bool frame_in_pieces = in_parts && !scene.output.stress;
  auto frame = [&](bool files) {
        const bool contact_files = files && (scene.output.contacts || scene.output.stress || scene.output.fields.cell > 0);
        const bool want_records = !planes.empty() || contact_files;
        const bool whole = !in_parts || !scene.probes.empty() || contact_files || (files && !scene.output.trajectory.empty());
        const DemSystem::State state = whole ? sys.state() : DemSystem::State{};  // collective: every process calls it
        const DemStats now = sys.stats();
        std::vector<ContactRecord> records;
        if (want_records) {
          sys.refresh_ghosts();  // the pairs across processes with their partners' velocities now
          records = sys.contact_records(!contact_files);  // collective too; for wall loads alone, the wall contacts
        }
        if (files && frame_in_pieces) {
          write_particles_piece(dir, sys.owned_particles(), process_rank());
          const char done = 1;
          (void)halo->gather({&done, 1});  // every piece is in place before the index names it
          if (root) series->add(sys.time(), write_particles_pvtp(dir, sys.step_count(), process_count()));
        }
        if (!root) return;
        if (files && want_records) {
          if (scene.output.contacts) contact_series->add(sys.time(), write_contacts(dir, state, records));
          if (scene.output.fields.cell > 0)
            field_series->add(sys.time(), write_fields_vti(dir, state.step, coarse_grain(state, records, scene.settings.domain,
                                                                                            scene.output.fields)));
          const ContactFields fields = scene.output.stress ? contact_fields(state, records) : ContactFields{};
          if (!frame_in_pieces) series->add(sys.time(), write_particles_vtp(dir, state, scene.output.stress ? &fields : nullptr));
        } else if (files && !frame_in_pieces) {
          series->add(sys.time(), write_particles_vtp(dir, state));
        }
        stats->write(now, sys.step_count(), sys.time(),
                     extra.with(probes(probe_input(state.particles, scene.settings.gravity)), planes, records, flow.flow()));
        if (files) trajectory->write(state);
  };
  LoopResult r;
  if (in_parts) {
    OwnParts parts{sys};
    r = time_loop(parts, scene, resuming, n, scene.settings.dt, "particles", frame,
                  [&](const DemSystem::LocalState& st) {
                    const std::string path = checkpoint_path(dir, st.step);
                    const CheckpointPiece mine = write_checkpoint_piece(path, process_rank(), st);
                    // Gathered after every process wrote its piece: the index comes last.
                    const std::vector<char> bytes = halo->gather({reinterpret_cast<const char*>(&mine), sizeof mine});
                    std::vector<CheckpointPiece> pieces(bytes.size() / sizeof mine);
                    std::memcpy(pieces.data(), bytes.data(), pieces.size() * sizeof mine);
                    if (root) write_checkpoint_index(dir, st, scene.settings, flow.state_for(st.step), pieces);
                    return path;
                  },
                  0.15, between);
  } else {
    r = time_loop(sys, scene, resuming, n, scene.settings.dt, "particles", frame,
                  [&](const DemSystem::State& st) { return write_checkpoint(dir, st, scene.settings, flow.state_for(st.step)); },
                  0.15, between);
  }
  const DemStats st = sys.stats();
  print_rate(sys.step_count(), sys.time(), r, flow.empty() ? n : sys.particles().size());
  std::printf("contacts %zu, max overlap %.3g m, neighbour-list rebuilds %llu\n", st.contacts, st.max_overlap,
              static_cast<unsigned long long>(sys.rebuilds()));
  print_energies(st.kinetic, st.rotational, st.potential, st.elastic,
                 scene.output.energy ? std::optional<double>(st.dissipated) : std::nullopt);
  const double peak = peak_memory_bytes();
  if (halo) {
    double total[1] = {peak};
    halo->sum(total);
    std::printf("peak memory per process: largest %.0f MB, mean %.0f MB\n", halo->max(peak) / 1e6,
                total[0] / process_count() / 1e6);
  } else if (peak > 0) {
    std::printf("peak memory %.0f MB\n", peak / 1e6);
  }
  if (halo) {
    const DecompositionReport d = report(*halo);
    std::printf("processes %d (%d x %d x %d), particle imbalance %.1f %% (max / mean - 1), boundaries moved %d times; "
                "process 0 holds %.0f ghosts and sends %.0f bytes in %.0f messages per step\n",
                process_count(), d.dims[0], d.dims[1], d.dims[2], 100 * d.imbalance, d.rebalances, d.ghosts,
                d.halo_bytes_per_step, d.messages_per_step);
  }
  return r.status;
}

}  // namespace

void add_run_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run a scene (TOML, see docs/scene-format.md): DEM, SPH or spring-mass; without a scene, the built-in default: "
             "4,000 beads poured into a box");
  cmd->add_option("scene", o->scene, "scene file");
  cmd->add_option("--out", o->out, "output directory (default: the scene's [output] dir)");
  cmd->add_option("--threads", o->threads, "worker threads (default: all)")->check(CLI::PositiveNumber);
  cmd->add_option("--steps", o->steps, "total number of steps, overriding the scene");
  cmd->add_option("--resume", o->resume, "continue from a checkpoint written by a run of the same scene");
  cmd->callback([o, &action] { action = [o] { return run(*o); }; });
}

}  // namespace cascade::app

