// The CUDA backend's availability (gpu_backend.hpp): a build without CUDA says so; with it, the
// device query of cuda/device_query.cu.
#include "cascade/gpu/gpu_backend.hpp"

#include <memory>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/dem/step_backend.hpp"
#include "cascade/models/spring_mass_backend.hpp"

#if defined(CASCADE_CUDA) && CASCADE_CUDA
namespace cascade::gpu::cuda {
// cuda/device_query.cu: the devices' count (negative: the runtime's error in `error`) and names.
int device_count(std::string& error);
std::string device_names();
// cuda/device_dem.cu, cuda/device_spring_mass.cu
std::shared_ptr<StepBackend> make_dem_backend();
std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend();
}  // namespace cascade::gpu::cuda
#endif

namespace cascade::gpu {

int usable_devices(std::string& why) {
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
  if (run.kind != "spheres" && run.kind != "spring-mass")
    return "the GPU backend steps sphere DEM and spring-mass scenes only so far (this scene is of kind \"" +
           std::string(run.kind) + "\": docs/gpu.md); use device = \"cpu\"";
  if (run.several_processes) return "the GPU backend runs on one process; start it without mpirun";
  if (run.energy_ledger && run.kind == "spheres")
    return "the GPU backend does not keep the energy ledger yet ([output] energy = true); use device = \"cpu\"";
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
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  return on_a_device([] { return cuda::make_dem_backend(); });
#else
  return on_a_device([] { return std::shared_ptr<StepBackend>(); });  // (throws: no backend in this build)
#endif
}

std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend() {
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  return on_a_device([] { return cuda::make_spring_mass_backend(); });
#else
  return on_a_device([] { return std::shared_ptr<models::SpringMassBackend>(); });
#endif
}

}  // namespace cascade::gpu
