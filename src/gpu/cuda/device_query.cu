// The CUDA devices this process sees (gpu_backend.cpp asks).
#include <cuda_runtime.h>

#include <string>

namespace cascade::gpu::cuda {

int device_count(std::string& error) {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess) {
    error = cudaGetErrorString(e);
    return -1;
  }
  return n;
}

std::string device_names() {
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) return "";
  std::string names;
  for (int d = 0; d < n; ++d) {
    cudaDeviceProp p{};
    if (cudaGetDeviceProperties(&p, d) != cudaSuccess) continue;
    if (!names.empty()) names += ", ";
    names += std::string(p.name) + " sm_" + std::to_string(p.major) + std::to_string(p.minor);
  }
  return names;
}

}  // namespace cascade::gpu::cuda
