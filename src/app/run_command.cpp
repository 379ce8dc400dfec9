// `cascade run [SCENE.toml] [--out DIR] [--threads N] [--steps N] [--resume CHECKPOINT]`
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <functional>
#include <cstdio>
#include <filesystem>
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

namespace cascade::app {

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }

struct RunOptions {
  std::string scene;
  std::string out;
  int threads = 0;
  std::optional<std::uint64_t> steps;
  std::string resume;
};

using Clock = std::chrono::steady_clock;

// Step, simulated time, steps/s and ETA: redrawn in place on a terminal, otherwise a plain
// line every tenth of the run.
class Progress {
 public:
  Progress(std::uint64_t first, std::uint64_t last)
      : first_(first), last_(last), terminal_(isatty(STDERR_FILENO) != 0), start_(Clock::now()), shown_(start_) {}
  void update(std::uint64_t step, double time) {
    const auto now = Clock::now();
    const bool due = terminal_ ? now - shown_ > std::chrono::milliseconds(200)
                               : (step - first_) * 10 / std::max<std::uint64_t>(1, last_ - first_) > tenth_;
    if (!due && step != last_) return;
    shown_ = now;
    tenth_ = (step - first_) * 10 / std::max<std::uint64_t>(1, last_ - first_);
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? double(step - first_) / elapsed : 0.0;
    const double eta = rate > 0 ? double(last_ - step) / rate : 0.0;
    const double fraction = double(step - first_) / double(std::max<std::uint64_t>(1, last_ - first_));
    if (terminal_) {
      char bar[31];
      const int filled = static_cast<int>(fraction * 30);
      for (int i = 0; i < 30; ++i) bar[i] = i < filled ? '#' : '.';
      bar[30] = 0;
      std::fprintf(stderr, "\r[%s] step %llu/%llu  t = %.4g s  %.0f steps/s  ETA %.0f s   ", bar,
                   static_cast<unsigned long long>(step), static_cast<unsigned long long>(last_), time, rate, eta);
      if (step == last_) std::fputc('\n', stderr);
    } else {
      std::fprintf(stderr, "step %llu/%llu (%3.0f%%)  t = %.4g s  %.0f steps/s  ETA %.0f s\n",
                   static_cast<unsigned long long>(step), static_cast<unsigned long long>(last_), 100 * fraction,
                   time, rate, eta);
    }
    std::fflush(stderr);
  }
  void finish_line() const {
    if (terminal_) std::fputc('\n', stderr);
  }

 private:
  std::uint64_t first_, last_;
  bool terminal_;
  Clock::time_point start_, shown_;
  std::uint64_t tenth_ = 0;
};

// The time loop both kinds of scene share: frames every `every` steps, the last good state kept
// (written as a checkpoint if the run blows up), checkpoints every `checkpoint_every` steps and
// at the end, Ctrl-C saving the state. `checkpoint(state)` writes one and returns its path.
struct LoopResult {
  int status = 0;
  double wall = 0;
  std::uint64_t steps_done = 0;
};

// What happens at step boundaries besides stepping (insertion and outlets): `next(step)` is the
// first step after `step` with work, `at(step)` does it, `keep()` remembers its state with the
// last good one.
struct Boundaries {
  std::function<std::uint64_t(std::uint64_t)> next;
  std::function<void(std::uint64_t)> at;
  std::function<void()> keep;
  std::function<bool(std::uint64_t)> checkpoint;  // an [[events]] checkpoint at this step
};

// Both hooks in turn (events first, then insertion and outlets).
Boundaries both(Boundaries a, Boundaries b) {
  if (!a.at) return b;
  if (!b.at) return a;
  return {[a, b](std::uint64_t s) { return std::min(a.next(s), b.next(s)); },
          [a, b](std::uint64_t s) { a.at(s), b.at(s); },
          [a, b] {
            if (a.keep) a.keep();
            if (b.keep) b.keep();
          },
          [a, b](std::uint64_t s) { return (a.checkpoint && a.checkpoint(s)) || (b.checkpoint && b.checkpoint(s)); }};
}

template <class System, class Frame, class Checkpoint>
LoopResult time_loop(System& sys, const Scene& scene, bool resuming, std::size_t n, double dt, const char* noun,
                     Frame&& frame, Checkpoint&& checkpoint, double warn_above = 0.15, const Boundaries& between = {}) {
  const double ratio = dt / sys.critical_time_step();
  const bool root = process_rank() == 0;  // the others run quietly
  if (ratio > warn_above && root)
    std::fprintf(stderr, "cascade run: warning: dt is %.2f of the critical time step %.3g s (above %.2g)\n", ratio,
                 sys.critical_time_step(), warn_above);
  if (sys.step_count() > scene.steps)
    throw Error("the checkpoint is at step " + std::to_string(sys.step_count()) + ", beyond the run's " +
                std::to_string(scene.steps) + " steps");
  const std::uint64_t every = scene.output.every > 0 ? scene.output.every : std::max<std::uint64_t>(1, scene.steps / 100);
  if (!resuming) frame();
  if (root)
    std::fprintf(stderr, "cascade run: %s, %zu %s, %llu steps of %.3g s (%.2f of the critical step), %d process(es) x %d thread(s), output in %s\n",
                 scene.source.c_str(), n, noun, static_cast<unsigned long long>(scene.steps), dt, ratio, process_count(),
                 thread_count(), scene.output.dir.c_str());
  // Every checkpoint written, then the old ones beyond [output] keep_checkpoints removed.
  auto save = [&](const typename System::State& state) {
    const std::string path = checkpoint(state);
    if (root && scene.output.keep_checkpoints > 0) prune_checkpoints(scene.output.dir, scene.output.keep_checkpoints, path);
    note_progress(sys.step_count(), path);  // for the message should another process be lost
    return path;
  };
  if (between.at) between.at(sys.step_count());  // what is due where the run starts (or resumes)
  typename System::State last_good = sys.state();
  if (between.keep) between.keep();
  g_interrupted = 0;
  auto previous = std::signal(SIGINT, on_interrupt);
  const std::uint64_t first = sys.step_count();
  Progress progress(first, scene.steps);
  const auto start = Clock::now();
  LoopResult r;
  while (sys.step_count() < scene.steps) {
    try {
      // Up to the next frame, checkpoint or the end, and at most kChunk steps between looks at
      // the progress bar and Ctrl-C; a system with advance() runs them with fused kick passes.
      constexpr std::uint64_t kChunk = 32;
      const std::uint64_t now = sys.step_count();
      std::uint64_t next = std::min({scene.steps, (now / every + 1) * every, now + kChunk});
      if (const std::uint64_t c = scene.output.checkpoint_every; c > 0) next = std::min(next, (now / c + 1) * c);
      if (between.next) next = std::min(next, between.next(now));
      if constexpr (requires { sys.advance(next - now); })
        sys.advance(next - now);
      else
        for (std::uint64_t s = now; s < next; ++s) sys.step();
    } catch (const Error& e) {
      progress.finish_line();
      std::signal(SIGINT, previous);
      const std::string path = save(last_good);
      const std::string message = std::string(e.what()) + "\nthe last good state (step " +
                                  std::to_string(last_good.step) + ") is in " + path +
                                  "; resume with --resume after fixing the scene";
      if (dynamic_cast<const CollectiveError*>(&e)) throw CollectiveError(message);
      throw Error(message);
    }
    const std::uint64_t step = sys.step_count();
    if (step % every == 0 || step == scene.steps) {
      frame();
      last_good = sys.state();
      if (between.keep) between.keep();
    }
    if (scene.output.checkpoint_every > 0 && step % scene.output.checkpoint_every == 0) save(sys.state());
    // Insertion and outlets after the frame and the checkpoint of this step: a run resumed
    // from that checkpoint does them first, the same way.
    if (between.checkpoint && between.checkpoint(step) && !(scene.output.checkpoint_every > 0 &&
                                                            step % scene.output.checkpoint_every == 0))
      save(sys.state());
    if (between.at && step < scene.steps) {
      try {
        between.at(step);
      } catch (const Error& e) {
        progress.finish_line();
        std::signal(SIGINT, previous);
        throw Error(std::string(e.what()) + " (at step " + std::to_string(step) + ")");
      }
    }
    if (root) progress.update(step, sys.time());
    note_progress(step, "");
    // Under mpirun every process must leave the loop at the same step (the state is gathered).
    if (process_count() > 1 ? on_any_process(g_interrupted != 0) : g_interrupted != 0) {
      progress.finish_line();
      const std::string path = save(sys.state());
      std::fprintf(stderr, "cascade run: interrupted at step %llu; state saved in %s\n",
                   static_cast<unsigned long long>(step), path.c_str());
      r.status = 130;
      break;
    }
  }
  std::signal(SIGINT, previous);
  if (r.status == 0) save(sys.state());  // the final state
  r.wall = std::chrono::duration<double>(Clock::now() - start).count();
  r.steps_done = sys.step_count() - first;
  return r;
}

void print_energies(double kinetic, double rotational, double potential, double elastic) {
  std::printf("energy [J]: kinetic %.6g, rotational %.6g, potential %.6g, elastic %.6g, total %.6g\n", kinetic,
              rotational, potential, elastic, kinetic + rotational + potential + elastic);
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

// stats.csv columns NAME_fx, NAME_fy, NAME_fz, NAME_tx, NAME_ty, NAME_tz of every mesh wall
// after the probes': the force the particles exert on it and its torque about its axis point
// (a turning wall) or its position (docs/scene-format.md).
class WallLoads {
 public:
  WallLoads(const MeshScene& mesh, const MeshSystem& sys, std::vector<std::string> probe_columns)
      : columns_(std::move(probe_columns)) {
    const RigidBodies& b = sys.bodies();
    for (const auto& [id, name] : mesh.wall_names) {
      for (std::size_t i = 0; i < b.size(); ++i)
        if (b.id[i] == id) slots_.push_back(i);
      for (const char* c : {"_fx", "_fy", "_fz", "_tx", "_ty", "_tz"}) columns_.push_back(name + c);
    }
  }
  [[nodiscard]] const std::vector<std::string>& columns() const { return columns_; }
  std::span<const double> operator()(const MeshSystem& sys, std::span<const double> probes) {
    values_.assign(probes.begin(), probes.end());
    const RigidBodies& b = sys.bodies();
    for (std::size_t i : slots_) values_.insert(values_.end(), {b.fx[i], b.fy[i], b.fz[i], b.tx[i], b.ty[i], b.tz[i]});
    return values_;
  }

 private:
  std::vector<std::string> columns_;
  std::vector<std::size_t> slots_;
  std::vector<double> values_;
};

// [[events]] at their step boundaries, after that step's frame and checkpoints (an event
// checkpoint too): a checkpoint of step S holds the state before the events of S. A run that
// resumes from S replays the events before S on the fresh system before it restores the state.
class EventRun {
 public:
  explicit EventRun(const Scene& scene) : scene_(scene) {}
  template <class System>
  void replay_before(System& sys, std::uint64_t step) {
    while (next_ < scene_.events.size() && scene_.events[next_].step < step) apply(sys, scene_.events[next_++]);
  }
  template <class System>
  Boundaries boundaries(System& sys) {
    if (scene_.events.empty()) return {};
    return {[this](std::uint64_t step) {
              for (std::size_t k = next_; k < scene_.events.size(); ++k)
                if (scene_.events[k].step > step) return scene_.events[k].step;
              return ~std::uint64_t{0};
            },
            [this, &sys](std::uint64_t step) {
              while (next_ < scene_.events.size() && scene_.events[next_].step <= step) apply(sys, scene_.events[next_++]);
            },
            {},
            [this](std::uint64_t step) {
              for (std::size_t k = next_; k < scene_.events.size() && scene_.events[k].step <= step; ++k)
                if (scene_.events[k].step == step && scene_.events[k].action == EventDef::Action::kCheckpoint) return true;
              return false;
            }};
  }

 private:
  template <class System>
  void apply(System& sys, const EventDef& e) {
    switch (e.action) {
      case EventDef::Action::kRemoveWall:
      case EventDef::Action::kAddWall: {
        const bool on = e.action == EventDef::Action::kAddWall;
        const WallRef& w = scene_.walls[e.wall];
        for (std::size_t p : w.planes) set_plane(sys, p, on);
        if (w.body_id) set_body(sys, *w.body_id, on);
        break;
      }
      case EventDef::Action::kGravity: sys.set_gravity(e.gravity); break;
      case EventDef::Action::kMaterial: sys.set_material(static_cast<std::size_t>(e.material), e.values); break;
      case EventDef::Action::kCheckpoint: break;
    }
  }
  static void set_plane(DemSystem& s, std::size_t p, bool on) { s.set_wall_active(p, on); }
  static void set_plane(World& w, std::size_t p, bool on) { w.set_plane_active(p, on); }
  static void set_plane(MeshSystem& m, std::size_t p, bool on) { m.set_plane_active(p, on); }
  static std::size_t body_index(const RigidBodies& b, std::uint32_t id) {
    for (std::size_t i = 0; i < b.size(); ++i)
      if (b.id[i] == id) return i;
    throw Error("no body with id " + std::to_string(id));
  }
  static void set_body(DemSystem&, std::uint32_t, bool) {}  // (a sphere scene has no mesh wall)
  static void set_body(World& w, std::uint32_t id, bool on) { w.set_body_active(body_index(w.bodies().bodies(), id), on); }
  static void set_body(MeshSystem& m, std::uint32_t id, bool on) { m.set_active(body_index(m.bodies(), id), on); }

  const Scene& scene_;
  std::size_t next_ = 0;
};

// A checkpoint of another scene: without insertion or outlets the particle count is the scene's.
void check_count(std::size_t in_checkpoint, std::size_t in_scene, const class FlowRun& flow, const std::string& path);

// [[insert]] and [[remove]] for a system with add/remove (a DemSystem or a World): the flow,
// its counters at the last good state, and the stats columns.
class FlowRun {
 public:
  FlowRun(const Scene& scene, std::uint64_t first_id)
      : flow_(scene.inserts, scene.removes, scene.settings.materials, scene.settings.walls, scene.settings.dt, first_id) {}
  [[nodiscard]] bool empty() const { return flow_.empty(); }
  template <class System, class Add, class Remove>
  Boundaries boundaries(System& sys, Add&& add, Remove&& remove) {
    if (flow_.empty()) return {};
    return {[this](std::uint64_t step) { return flow_.next_due(step); },
            [this, &sys, add, remove](std::uint64_t step) {
              if (!flow_.due(step)) return;
              FlowChanges c = flow_.changes(particles_of(sys), step, sys.time());
              if (!c.removed.empty()) remove(c.removed);
              if (c.added.size() > 0) add(c.added);
            },
            [this, &sys] { kept_ = flow_.state(), kept_step_ = sys.step_count(); },
            {}};
  }
  /// The counters that go with a state of step `step`: those kept with the last good state of
  /// that step (taken before that step's insertion), else the current ones (a checkpoint is
  /// written before its step's insertion).
  [[nodiscard]] const FlowState* state_for(std::uint64_t step) const {
    return step == kept_step_ ? &kept_ : &flow_.state();
  }
  void restore(FlowState st) { flow_.restore(std::move(st)); }
  [[nodiscard]] const ParticleFlow& flow() const { return flow_; }

 private:
  static const Particles& particles_of(const DemSystem& s) { return s.particles(); }
  static const Particles& particles_of(const World& w) { return w.spheres().particles(); }
  ParticleFlow flow_;
  FlowState kept_;
  std::uint64_t kept_step_ = ~std::uint64_t{0};
};

void check_count(std::size_t in_checkpoint, std::size_t in_scene, const FlowRun& flow, const std::string& path) {
  if (flow.empty() && in_checkpoint != in_scene)
    throw Error(path + ": checkpoint: it holds " + std::to_string(in_checkpoint) + " particles, the scene " +
                std::to_string(in_scene));
}

// The stats.csv columns of probes, walls and flow, in that order, and a row's values.
struct ExtraColumns {
  std::vector<std::string> names;
  std::vector<double> values;
  std::span<const double> with_flow(std::span<const double> before, const ParticleFlow& flow) {
    values.assign(before.begin(), before.end());
    flow.values(values);
    return values;
  }
};

std::vector<Wall> as_walls(const std::vector<Plane>& planes) {
  std::vector<Wall> walls;
  for (const Plane& p : planes) walls.push_back(Wall{p.point, p.normal, -1, p.label});
  return walls;
}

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
        [&] {
          if (sys.passive()) {
            series.add(sys.time(), write_model_vtp(dir, *sys.passive()));
            vortons.add(sys.time(), write_model_vtp(dir, sys, "vortons"));
          } else {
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
        [&] {
          series.add(sys.time(), write_model_vtp(dir, sys));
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
    write_walls_vtp(dir, as_walls(sys.settings().walls), sys.settings().domain.box);
    write_boundary_vtp(dir, sys);
    ModelStatsCsv stats(dir, resuming, sys, models::probe_columns(scene.probes));
    const LoopResult r = time_loop(
        sys, scene, resuming, n, sys.settings().dt, "SPH particles",
        [&] {
          series.add(sys.time(), write_model_vtp(dir, sys));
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
  write_walls_vtp(dir, as_walls(sys.settings().walls), sys.settings().domain.box);
  ModelStatsCsv stats(dir, resuming, sys, models::probe_columns(scene.probes));
  const LoopResult r = time_loop(
      sys, scene, resuming, n, sys.settings().dt, "spring-mass particles",
      [&] {
        series.add(sys.time(), write_model_vtp(dir, sys));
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
  StatsCsv stats(dir, resuming, loads.columns());
  TrajectoryCsv trajectory(dir, scene.output.trajectory, resuming);
  ProbeValues probes(scene.probes);
  const Boundaries between = events.boundaries(sys);
  const LoopResult r = time_loop(
      sys, scene, resuming, n, scene.mesh.settings.dt, "mesh bodies",
      [&] {
        series.add(sys.time(), write_mesh_particles_vtp(dir, sys));
        stats.write(sys, loads(sys, probes(probe_input(sys.bodies(), scene.mesh.settings.gravity))));
        trajectory.write(sys);
      },
      [&](const MeshSystem::State& st) { return write_mesh_checkpoint(dir, st, sys); }, 0.15, between);
  const MeshStats st = sys.stats();
  const MeshTimings& t = sys.timings();
  print_rate(sys.step_count(), sys.time(), r, n);
  std::printf("contacts %zu, max overlap %.3g m; contact detection: broad phase %.3f s, pre-check %.3f s, "
              "triangles %.3f s (%llu triangle pairs)\n", st.contacts, st.max_overlap, t.broad_phase, t.pre_check,
              t.triangles, static_cast<unsigned long long>(t.triangle_pairs));
  print_energies(st.kinetic, st.rotational, st.potential, st.elastic);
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
  PvdSeries spheres(dir), bodies(dir, "bodies.pvd"), contact_series(dir, "contacts.pvd");
  if (resuming) continue_outputs(dir, world.step_count(), {&spheres, &bodies, &contact_series});
  WallLoads loads(scene.mesh, world.bodies(), models::probe_columns(scene.probes));
  ExtraColumns extra{loads.columns(), {}};
  for (const std::string& c : flow.flow().columns()) extra.names.push_back(c);
  StatsCsv stats(dir, resuming, extra.names);
  TrajectoryCsv trajectory(dir, scene.output.trajectory, resuming);
  ProbeValues probes(scene.probes);
  const Boundaries between = both(events.boundaries(world), flow.boundaries(
      world, [&](const Particles& added) { world.add_spheres(added); },
      [&](std::span<const std::uint32_t> ids) { world.remove_spheres(ids); }));
  const LoopResult r = time_loop(
      world, scene, resuming, n, scene.settings.dt, "particles (spheres and mesh bodies)",
      [&] {
        const DemSystem::State state = world.spheres().state();
        if (scene.output.contacts || scene.output.stress) {
          std::vector<ContactRecord> records = world.spheres().contact_records();
          for (const ContactRecord& c : body_contact_records(world.coupling().contacts(), world.bodies().bodies()))
            records.push_back(c);
          if (scene.output.contacts) contact_series.add(world.time(), write_contacts(dir, state, records));
          if (scene.output.stress) {
            const ContactFields fields = contact_fields(state, records);
            spheres.add(world.time(), write_particles_vtp(dir, state, &fields));
          } else {
            spheres.add(world.time(), write_particles_vtp(dir, state));
          }
        } else {
          spheres.add(world.time(), write_particles_vtp(dir, state));
        }
        bodies.add(world.time(), write_mesh_particles_vtp(dir, world.bodies(), "bodies"));
        stats.write(world.stats(), world.step_count(), world.time(),
                    extra.with_flow(loads(world.bodies(), probes(probe_input(state.particles, scene.settings.gravity))),
                                    flow.flow()));
        trajectory.write(state);
      },
      [&](const World::State& st) { return write_world_checkpoint(dir, st, world, flow.state_for(st.spheres.step)); },
      0.15, between);
  const DemStats st = world.stats();
  print_rate(world.step_count(), world.time(), r, n);
  std::printf("contacts %zu (sphere-body %zu), max overlap %.3g m, neighbour-list rebuilds %llu\n", st.contacts,
              world.coupling().stats().contacts, st.max_overlap,
              static_cast<unsigned long long>(world.spheres().rebuilds()));
  print_energies(st.kinetic, st.rotational, st.potential, st.elastic);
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

int run_scene(Scene& scene, const RunOptions& o);

int run(const RunOptions& o) {
  if (o.threads > 0) set_thread_count(o.threads);
  if (process_rank() != 0) std::freopen("/dev/null", "w", stdout);  // one summary, from the first process
  Scene scene = o.scene.empty() ? parse_scene(kDefaultScene, "built-in default scene") : load_scene(o.scene);
  const int status = run_scene(scene, o);
  if (status == 0 && process_rank() == 0) render_after_run(scene);
  return status;
}

int run_scene(Scene& scene, const RunOptions& o) {
  if (!o.out.empty()) scene.output.dir = o.out;
  if (o.steps) scene.steps = *o.steps;
  const std::string& dir = scene.output.dir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create the output directory (" + ec.message() + ")");
  if (process_count() > 1 && (scene.output.contacts || scene.output.stress))
    throw Error(scene.source + ": [output] contacts and stress are written on one process for now; start it without mpirun");
  if (process_count() > 1 && !scene.events.empty())
    throw Error(scene.source + ": [[events]] run on one process for now; start it without mpirun");
  if (process_count() > 1 && (!scene.inserts.empty() || !scene.removes.empty()))
    throw Error(scene.source + ": [[insert]] and [[remove]] run on one process for now; start it without mpirun");
  if (process_count() > 1 && (scene.model.kind != ModelKind::kDem || scene.is_mesh()))
    throw Error(scene.source + ": only sphere DEM scenes run on several processes; start it without mpirun");
  if (scene.model.kind != ModelKind::kDem) return run_model(scene, o);
  if (scene.is_world()) return run_world(scene, o);
  if (scene.is_mesh()) return run_mesh(scene, o);

  // With several processes every one reads the scene and keeps the particles of its
  // sub-domain; the first writes the output from states gathered to it (docs/parallel.md).
  const std::size_t n = scene.particles.size();
  const bool root = process_rank() == 0;
  std::unique_ptr<Halo> halo;
  std::unique_ptr<DemSystem> system;
  try {
    halo = make_halo(scene.settings, scene.parallel);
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
  FlowRun flow(scene, n);
  EventRun events(scene);
  if (resuming) {
    FlowState counters;
    DemSystem::State state = read_checkpoint(o.resume, scene.settings, &counters);
    check_count(state.particles.size(), n, flow, o.resume);
    events.replay_before(sys, state.step);
    sys.restore(std::move(state));
    flow.restore(std::move(counters));
  }
  std::optional<PvdSeries> series, contact_series;
  std::optional<StatsCsv> stats;
  std::optional<TrajectoryCsv> trajectory;
  if (root) {
    write_walls_vtp(dir, scene.settings);
    series.emplace(dir);
    contact_series.emplace(dir, "contacts.pvd");
    if (resuming) continue_outputs(dir, sys.step_count(), {&*series, &*contact_series});
    std::vector<std::string> columns = models::probe_columns(scene.probes);
    for (const std::string& c : flow.flow().columns()) columns.push_back(c);
    stats.emplace(dir, resuming, columns);
    trajectory.emplace(dir, scene.output.trajectory, resuming);
  }
  ProbeValues probes(scene.probes);
  ExtraColumns extra;
  const Boundaries between = both(events.boundaries(sys), flow.boundaries(
      sys, [&](const Particles& added) { sys.add_particles(added); },
      [&](std::span<const std::uint32_t> ids) { sys.remove_particles(ids); }));
  const LoopResult r = time_loop(
      sys, scene, resuming, n, scene.settings.dt, "particles",
      [&] {
        const DemSystem::State state = sys.state();  // collective: every process calls it
        const DemStats now = sys.stats();
        if (!root) return;
        if (scene.output.contacts || scene.output.stress) {
          const std::vector<ContactRecord> records = sys.contact_records();
          if (scene.output.contacts) contact_series->add(sys.time(), write_contacts(dir, state, records));
          const ContactFields fields = scene.output.stress ? contact_fields(state, records) : ContactFields{};
          series->add(sys.time(), write_particles_vtp(dir, state, scene.output.stress ? &fields : nullptr));
        } else {
          series->add(sys.time(), write_particles_vtp(dir, state));
        }
        stats->write(now, sys.step_count(), sys.time(),
                     extra.with_flow(probes(probe_input(state.particles, scene.settings.gravity)), flow.flow()));
        trajectory->write(state);
      },
      [&](const DemSystem::State& st) {
        return root ? write_checkpoint(dir, st, scene.settings, flow.state_for(st.step)) : std::string("(written by process 0)");
      },
      0.15, between);
  const DemStats st = sys.stats();
  print_rate(sys.step_count(), sys.time(), r, flow.empty() ? n : sys.particles().size());
  std::printf("contacts %zu, max overlap %.3g m, neighbour-list rebuilds %llu\n", st.contacts, st.max_overlap,
              static_cast<unsigned long long>(sys.rebuilds()));
  print_energies(st.kinetic, st.rotational, st.potential, st.elastic);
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
