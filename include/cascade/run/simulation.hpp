#pragma once
/// \file A run of any scene: the system of its kind (spheres, mesh bodies, a world of both, SPH,
/// spring-mass, fire, vortons) with what its [output], [[events]], [[insert]] and [[remove]]
/// ask for at the step boundaries — frames, stats.csv, checkpoints, staged changes, the flow.
/// `cascade run` and the Python module drive it; each kind is one entry of simulation_kinds().
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "cascade/core/device.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/math.hpp"
#include "cascade/io/scene.hpp"

namespace cascade {

class DemSystem;
class MeshSystem;
class World;
class Halo;
namespace models {
class ParticleSet;
}

/// What the command line (or a Python call) adds to the scene.
struct RunOptions {
  std::string out;                     ///< output folder instead of the scene's [output] dir
  std::optional<std::uint64_t> steps;  ///< the run's length instead of the scene's
  std::string resume;                  ///< a checkpoint of this scene to continue from
  bool quiet = false;                  ///< no banner and no progress line on stderr
  std::optional<Device> device;        ///< where to step instead of the scene's [simulation] device
};

/// What a run's stepping did so far.
struct RunResult {
  int status = 0;   ///< 0, or 130 when Ctrl-C stopped it (the state saved)
  double wall = 0;  ///< seconds spent stepping, with what was written and done on the way
  double in_steps = 0;  ///< of `wall`, the seconds in the steps themselves (not output, events, flow)
  std::uint64_t steps_done = 0;
};

/// A run of one scene, whichever kind (make_simulation builds it).
class Simulation {
 public:
  virtual ~Simulation() = default;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// The scene as read (its particles handed to the system).
  [[nodiscard]] const Scene& scene() const { return scene_; }
  /// The name of the kind (simulation_kinds()).
  [[nodiscard]] virtual const char* kind() const = 0;
  [[nodiscard]] virtual std::uint64_t step_count() const = 0;
  [[nodiscard]] virtual double time() const = 0;
  [[nodiscard]] virtual double dt() const = 0;

  /// Steps to step `last`, writing on the way what the scene's [output] asks for and applying
  /// its events and flow; the first call also writes the first frame. Past the scene's `steps`
  /// frames and rows go on, its events and flow do not. cascade::Error if the run blows up (the
  /// last good state is saved; the message names the checkpoint). The result's wall time and
  /// steps count from the first call.
  virtual RunResult run_to(std::uint64_t last) = 0;
  /// From now on, whether run_to may leave its last step open (DemSystem::advance with
  /// StepEnd::kOpen: that step's second half kick fused into the next call's first pass) where
  /// nothing is written or changed at that step — for a driver that steps a few at a time and
  /// reads only positions in between. Every other call closes it first; the same bits either
  /// way. Sphere scenes on one process; the other kinds always close their steps.
  virtual void leave_steps_open(bool open) { (void)open; }
  /// From now on, whether the spheres' arrays that growth (insertion) replaces stay allocated
  /// until this is turned off (DemSystem::retain_replaced_storage): for NumPy views on them.
  virtual void retain_replaced_storage(bool on) { (void)on; }
  /// Writes a checkpoint of the current state into the output folder; its path.
  virtual std::string checkpoint() = 0;
  /// Where the last run_to that Ctrl-C stopped saved the state.
  [[nodiscard]] virtual const std::string& interrupted_at() const = 0;
  /// The end of a `cascade run`: the final checkpoint and the summary lines on stdout
  /// (`result`: what run_to returned).
  virtual void finish(const RunResult& result) = 0;

  /// Gravity from now on (as an [[events]] gravity change); cascade::Error for a kind without it.
  virtual void set_gravity(const Vec3& g) = 0;
  [[nodiscard]] virtual Vec3 gravity() const = 0;

  /// Between steps: the velocities of the spheres with these ids (`v`: vx, vy, vz per id)
  /// [m/s]; cascade::Error naming an unknown id or a value that is not finite, or for a kind
  /// without spheres (nothing changes then).
  virtual void set_velocities(std::span<const std::uint32_t> ids, std::span<const double> v) = 0;
  /// Between steps: the spheres with these ids placed at `x` (x, y, z per id) [m]
  /// (DemSystem::set_positions); cascade::Error as set_velocities, and for a run on several
  /// processes.
  virtual void set_positions(std::span<const std::uint32_t> ids, std::span<const double> x) {
    (void)ids, (void)x;
    throw Error(scene_.source + ": this scene has no spheres whose positions could be set");
  }

  /// The groups the scene holds (nullptr where it has none of that kind).
  [[nodiscard]] virtual const DemSystem* spheres() const { return nullptr; }
  [[nodiscard]] virtual const MeshSystem* bodies() const { return nullptr; }
  [[nodiscard]] virtual const World* world() const { return nullptr; }
  [[nodiscard]] virtual const models::ParticleSet* model_particles() const { return nullptr; }

 protected:
  explicit Simulation(Scene scene) : scene_(std::move(scene)) {}
  Scene scene_;
};

/// One kind of scene: its name, whether a scene is of it, and how to make its run (`halo`: the
/// domain decomposition a sphere scene read per process was cut for, else nullptr).
struct SimulationKind {
  const char* name;
  bool (*accepts)(const Scene&);
  bool several_processes;  ///< runs under mpirun
  std::unique_ptr<Simulation> (*make)(Scene scene, const RunOptions& options, std::unique_ptr<Halo> halo);
};
/// Every kind, in the order they are asked (the first that accepts a scene runs it).
[[nodiscard]] std::span<const SimulationKind> simulation_kinds();

/// The run of `scene`: options applied, the output folder created, the system of its kind built
/// (cascade::Error naming the scene for bad input), a checkpoint restored when resuming.
[[nodiscard]] std::unique_ptr<Simulation> make_simulation(Scene scene, const RunOptions& options,
                                                          std::unique_ptr<Halo> halo = nullptr);

}  // namespace cascade
