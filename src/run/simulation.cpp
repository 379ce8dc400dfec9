// The registry of kinds and the set-up every run shares.
#include "cascade/run/simulation.hpp"

#include <array>
#include <filesystem>

#include "cascade/core/error.hpp"
#include "cascade/dem/halo.hpp"
#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/parallel/processes.hpp"
#include "kinds.hpp"

namespace cascade {

std::span<const SimulationKind> simulation_kinds() {
  using namespace run_detail;
  // The models first (a [model] kind decides), then a world before mesh particles alone.
  static const std::array<SimulationKind, 7> kinds{kVortexKind, kFireKind, kSphKind, kSpringMassKind,
                                                   kWorldKind,  kMeshKind, kSphereKind};
  return kinds;
}

std::unique_ptr<Simulation> make_simulation(Scene scene, const RunOptions& options, std::unique_ptr<Halo> halo) {
  if (!options.out.empty()) scene.output.dir = options.out;
  if (options.steps) scene.steps = *options.steps;
  if (options.device) scene.device = *options.device;
  const SimulationKind* kind = nullptr;
  for (const SimulationKind& k : simulation_kinds())
    if (!kind && k.accepts(scene)) kind = &k;
  if (!kind) throw Error(scene.source + ": no kind of run takes this scene");  // (every scene is one of them)
  // Before anything is written: a run that asks for the GPU and cannot have it stops, saying why.
  if (scene.device == Device::gpu)
    gpu::require_gpu_run(scene.source, {kind->name, process_count() > 1,
                                        scene.model.kind == ModelKind::kSph &&
                                            scene.model.sph.solver == models::SphSettings::Solver::kIisph});
  std::error_code ec;
  std::filesystem::create_directories(scene.output.dir, ec);
  if (ec) throw Error(scene.output.dir + ": cannot create the output directory (" + ec.message() + ")");
  // The scene beside its output: a checkpoint there resumes without naming it.
  if (process_rank() == 0) write_scene_record(scene.output.dir, scene);
  std::string().swap(scene.text);  // (a scene of many listed particles: its text is large)
  if (process_count() > 1 && !kind->several_processes)
    throw Error(scene.source + ": only sphere DEM scenes run on several processes; start it without mpirun");
  return kind->make(std::move(scene), options, std::move(halo));
}

}  // namespace cascade
