#pragma once
/// \file The CUDA backend as the rest of Cascade sees it (docs/gpu.md): whether this build has
/// one, what devices it sees, and the one clear error a run that asks for the GPU gets when it
/// cannot have it. The kernels' per-element bodies live with their layers (grid/grid_bodies.hpp,
/// dem/dem_bodies.hpp)
/// and run on the host in every build; the launches (src/gpu/cuda/*.cu) exist only where CMake
/// found nvcc (CASCADE_CUDA).

#include <memory>
#include <string>
#include <string_view>

namespace cascade {
class StepBackend;  // dem/step_backend.hpp
namespace models {
class SpringMassBackend;  // models/spring_mass_backend.hpp
class SphBackend;         // models/sph_backend.hpp
class FireBackend;        // models/fire_backend.hpp
}
}  // namespace cascade

namespace cascade::gpu {

/// The CUDA devices this process can use: 0 with `why` set when there is none (no CUDA backend
/// in this build, the runtime's error, or no device visible). With the environment variable
/// CASCADE_GPU=host, one: the device emulated on the host (host_emulation.hpp), which the
/// backends below then are — for tests of a GPU run's whole path where there is no GPU.
[[nodiscard]] int usable_devices(std::string& why);

/// One line for `cascade --version`: "gpu none (...why...)" or "gpu cuda: N device(s) (name, ...)".
[[nodiscard]] std::string description();

/// What the GPU backend steps so far: the sphere DEM (kind "spheres"), the spring-mass model
/// (kind "spring-mass"), SPH's weakly compressible solver (kind "sph") and the fire particles
/// (kind "fire"), on one process. The run's facts it is asked about.
struct GpuRunFacts {
  std::string_view kind;  ///< SimulationKind::name
  bool several_processes = false;
  bool implicit_solver = false;  ///< SPH with solver = "iisph"
};

/// Why a run cannot step on the GPU here: no CUDA backend in this build, no CUDA device, or a
/// run the backend does not step; empty if it can.
[[nodiscard]] std::string why_no_gpu_run(const GpuRunFacts& run);

/// Throws cascade::Error "WHERE: device = "gpu": REASON" unless the GPU can step the run.
void require_gpu_run(std::string_view where, const GpuRunFacts& run);

/// The sphere DEM's steps on the first CUDA device (DemSystem::set_step_backend); throws
/// cascade::Error saying why where there is none.
[[nodiscard]] std::shared_ptr<StepBackend> make_dem_backend();
/// The spring-mass model's (SpringMassSystem::set_step_backend); the same errors.
[[nodiscard]] std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend();
/// SPH's (SphSystem::set_step_backend); the same errors.
[[nodiscard]] std::shared_ptr<models::SphBackend> make_sph_backend();
/// The fire particles' (FireSystem::set_step_backend); the same errors.
[[nodiscard]] std::shared_ptr<models::FireBackend> make_fire_backend();

}  // namespace cascade::gpu
