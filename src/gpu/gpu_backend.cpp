// The CUDA backend's availability (gpu_backend.hpp): a build without CUDA says so; with it, the
// device query of cuda/device_query.cu.
#include "cascade/gpu/gpu_backend.hpp"

#include <string>

#include "cascade/core/error.hpp"

#if defined(CASCADE_CUDA) && CASCADE_CUDA
namespace cascade::gpu::cuda {
// cuda/device_query.cu: the devices' count (negative: the runtime's error in `error`) and names.
int device_count(std::string& error);
std::string device_names();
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

std::string why_no_gpu_run() {
  std::string why;
  if (usable_devices(why) == 0) return why;
  // The grid's kernels exist (src/gpu/cuda/device_grid.cu); the scenes' steps on the device do not yet.
  return "the CUDA backend does not step scenes yet (it holds the grid's kernels only: docs/gpu.md); use device = \"cpu\"";
}

void require_gpu_run(std::string_view where) {
  const std::string why = why_no_gpu_run();
  if (!why.empty()) throw Error(std::string(where) + ": device = \"gpu\": " + why);
}

}  // namespace cascade::gpu
