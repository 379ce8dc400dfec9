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

bool built_with_cuda() {
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  return true;
#else
  return false;
#endif
}

namespace {

constexpr const char* kNoBackend =
    "this build has no GPU backend: CMake found no CUDA compiler (nvcc) when it was configured "
    "(rebuild on a machine with the CUDA toolkit, where CASCADE_CUDA turns on: docs/gpu.md)";

}  // namespace

std::string description() {
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  std::string error;
  const int n = cuda::device_count(error);
  if (n < 0) return "gpu cuda: no device (" + error + ")";
  if (n == 0) return "gpu cuda: no device";
  return "gpu cuda: " + std::to_string(n) + " device(s) (" + cuda::device_names() + ")";
#else
  return "gpu none (no CUDA backend in this build)";
#endif
}

std::string why_no_gpu_run() {
#if defined(CASCADE_CUDA) && CASCADE_CUDA
  std::string error;
  const int n = cuda::device_count(error);
  if (n < 0) return "no CUDA device can be used (" + error + ")";
  if (n == 0) return "no CUDA device is visible to this process";
  // The grid's kernels exist (src/gpu/cuda/grid.cu); the scenes' steps on the device do not yet.
  return "the CUDA backend does not step scenes yet (it holds the grid's kernels only: docs/gpu.md); use device = \"cpu\"";
#else
  return kNoBackend;
#endif
}

void require_gpu_run(std::string_view where) {
  const std::string why = why_no_gpu_run();
  if (!why.empty()) throw Error(std::string(where) + ": device = \"gpu\": " + why);
}

}  // namespace cascade::gpu
