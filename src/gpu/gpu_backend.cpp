// The CUDA backend's availability (gpu_backend.hpp): a build without CUDA says so; with it, the
// device query of cuda/device_query.cu; CASCADE_GPU=host, the device emulated on the host.
#include "cascade/gpu/gpu_backend.hpp"

#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>

#include "cascade/core/error.hpp"
#include "cascade/dem/step_backend.hpp"
#include "cascade/gpu/host_emulation.hpp"
#include "cascade/models/fire_backend.hpp"
#include "cascade/models/sph_backend.hpp"
#include "cascade/models/spring_mass_backend.hpp"

#if defined(CASCADE_CUDA) && CASCADE_CUDA
namespace cascade::gpu::cuda {
// cuda/device_query.cu: the devices' count (negative: the runtime's error in `error`) and names.
int device_count(std::string& error);
std::string device_names();
// cuda/device_dem.cu, cuda/device_spring_mass.cu, cuda/device_sph.cu, cuda/device_fire.cu
std::shared_ptr<StepBackend> make_dem_backend();
std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend();
std::shared_ptr<models::SphBackend> make_sph_backend();
std::shared_ptr<models::FireBackend> make_fire_backend();
}  // namespace cascade::gpu::cuda
#endif

namespace cascade::gpu {

namespace {
// CASCADE_GPU=host: the device emulated on the host (host_emulation.hpp), for tests of a GPU run's
// whole path on machines without one. Any other value is an error a run reports.
enum class Emulation { kNone, kHost, kUnknown };
Emulation emulation() {
  const char* v = std::getenv("CASCADE_GPU");
  if (v == nullptr || *v == '\0') return Emulation::kNone;
  return std::string_view(v) == "host" ? Emulation::kHost : Emulation::kUnknown;
}
constexpr const char* kEmulated = "host emulation (CASCADE_GPU=host: the device's bodies run on the CPU, for tests)";
}  // namespace

int usable_devices(std::string& why) {
  if (const Emulation e = emulation(); e != Emulation::kNone) {
    if (e == Emulation::kHost) return 1;
    why = "the environment variable CASCADE_GPU is \"" + std::string(std::getenv("CASCADE_GPU")) +
          "\"; it takes only \"host\" (the device emulated on the CPU, for tests) or nothing";
    return 0;
  }
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  std::string error;
  const int n = cuda::device_count(error);
  if (n < 0) why = "no CUDA device can be used (" + error + ")";
  else if (n == 0) why = "no CUDA device is visible to this process";
  return n > 0 ? n : 0;
#else
  why = "this build has no GPU backend: CMake found no CUDA compiler (nvcc) when it was configured "
        "(rebuild on a machine with the CUDA toolkit, where CASCADE_CUDA turns on: docs/gpu.md)";
  return 0;
#endif
}

std::string description() {
  if (emulation() == Emulation::kHost) return std::string("gpu ") + kEmulated;
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  std::string why;
  const int n = usable_devices(why);
  if (n == 0) return "gpu cuda: " + why;
  return "gpu cuda: " + std::to_string(n) + " device(s) (" + cuda::device_names() + ")";
#else
  return "gpu none (no CUDA backend in this build)";
#endif
}

std::string why_no_gpu_run(const GpuRunFacts& run) {
  // What the backend steps first: that answer holds on any machine.
  if (run.kind != "spheres" && run.kind != "spring-mass" && run.kind != "sph" && run.kind != "fire")
    return "the GPU backend steps sphere DEM, spring-mass, SPH and fire scenes only so far (this scene is of kind \"" +
           std::string(run.kind) + "\": docs/gpu.md); use device = \"cpu\"";
  if (run.implicit_solver)
    return "the GPU backend runs SPH's weakly compressible solver (this scene has solver = \"iisph\": docs/gpu.md); "
           "use device = \"cpu\" or the weakly compressible solver";
  if (run.several_processes) return "the GPU backend runs on one process; start it without mpirun";
  std::string why;
  if (usable_devices(why) == 0) return why;
  return {};
}

void require_gpu_run(std::string_view where, const GpuRunFacts& run) {
  const std::string why = why_no_gpu_run(run);
  if (!why.empty()) throw Error(std::string(where) + ": device = \"gpu\": " + why);
}

namespace {
// The backend `make` gives, where a device is usable.
template <class Make>
auto on_a_device(Make make) {
  std::string why;
  if (usable_devices(why) == 0) throw Error("device = \"gpu\": " + why);
  return make();
}
}  // namespace

std::shared_ptr<StepBackend> make_dem_backend() {
  if (emulation() == Emulation::kHost) return std::make_shared<HostDemBackend>();
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  return on_a_device([] { return cuda::make_dem_backend(); });
#else
  return on_a_device([] { return std::shared_ptr<StepBackend>(); });  // (throws: no backend in this build)
#endif
}

std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend() {
  if (emulation() == Emulation::kHost) return std::make_shared<HostSpringMassBackend>();
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  return on_a_device([] { return cuda::make_spring_mass_backend(); });
#else
  return on_a_device([] { return std::shared_ptr<models::SpringMassBackend>(); });
#endif
}

std::shared_ptr<models::SphBackend> make_sph_backend() {
  if (emulation() == Emulation::kHost) return std::make_shared<HostSphBackend>();
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  return on_a_device([] { return cuda::make_sph_backend(); });
#else
  return on_a_device([] { return std::shared_ptr<models::SphBackend>(); });
#endif
}

std::shared_ptr<models::FireBackend> make_fire_backend() {
  if (emulation() == Emulation::kHost) return std::make_shared<HostFireBackend>();
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  return on_a_device([] { return cuda::make_fire_backend(); });
#else
  return on_a_device([] { return std::shared_ptr<models::FireBackend>(); });
#endif
}

}  // namespace cascade::gpu
