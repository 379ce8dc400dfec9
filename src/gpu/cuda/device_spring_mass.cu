// The spring-mass step on a CUDA device (SpringMassBackend, models/spring_mass_backend.hpp), the
// sort into grid order and the Verlet list included: memory, copies and launches only. Every thread runs one of models/spring_mass_bodies.hpp's
// bodies — the functions SpringMassSystem's own loop and the gpu-host tests run, and the law
// its SIMD contact loop runs — so the device does the CPU's arithmetic in the CPU's order.
#include <cuda_runtime.h>

#include <cstdint>
#include <memory>
#include <string>

#include "cascade/models/spring_mass_backend.hpp"
#include "device_mirror.cuh"
#include "model_kernels.cuh"

namespace cascade::gpu::cuda {

namespace {

__global__ void own_kernel(models::SpringMassView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) models::spring_mass_own(i, v);
}

__global__ void contacts_kernel(models::SpringMassView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) models::spring_mass_contacts(i, v);
}

// The ids' scatter into slot_of_id.
__global__ void slots_kernel(const std::uint32_t* id, std::uint32_t n, std::uint32_t* slot_of_id) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s < n) slot_of_id[id[s]] = s;
}

class DeviceSpringMass final : public models::SpringMassBackend {
 public:
  explicit DeviceSpringMass(std::string name) : name_(std::move(name)) { check(cudaStreamCreate(&stream_), "stream"); }
  ~DeviceSpringMass() override { cudaStreamDestroy(stream_); }
  DeviceSpringMass(const DeviceSpringMass&) = delete;
  DeviceSpringMass& operator=(const DeviceSpringMass&) = delete;

  [[nodiscard]] const char* name() const override { return name_.c_str(); }
  void upload(const models::SpringMassView& host) override { mirror_.upload(host, for_each, stream_); }
  void download(const models::SpringMassView& host) override { mirror_.download(host, for_each, stream_); }

  KickResult kick(const models::KickDriftConstants& k) override {
    return kick_model<KickResult>(mirror_.dev, k, reduction_, stream_);
  }

  bool rebuild(const GridLayout& layout, double reach) override {
    // The sort and the rows (model_kernels.cuh), then slot_of_id.
    models::SpringMassView& v = mirror_.dev;
    rows_.rebuild(v, layout, reach, stream_);
    slot_of_id_.reserve(std::size_t{v.n} * sizeof(std::uint32_t));
    if (v.n > 0) slots_kernel<<<blocks_for(v.n), kBlock, 0, stream_>>>(v.id, v.n, static_cast<std::uint32_t*>(slot_of_id_.p));
    check(cudaGetLastError(), "slots");
    v.slot_of_id = static_cast<std::uint32_t*>(slot_of_id_.p);
    return true;
  }

  void download_order(std::uint32_t* id, double* x0, double* y0, double* z0) override {
    download_model_order(mirror_.dev, id, x0, y0, z0, stream_);
  }

  void forces() override {
    const models::SpringMassView& v = mirror_.dev;
    if (v.n == 0) return;
    own_kernel<<<blocks_for(v.n), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "own forces");
    contacts_kernel<<<blocks_for(v.n), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "contacts");
  }

 private:
  static constexpr auto for_each = [](const auto& host, auto& dev, auto&& f) { models::for_each_array(host, dev, f); };
  std::string name_;
  cudaStream_t stream_{};
  KickReduction reduction_;
  Mirror<models::SpringMassView> mirror_;
  DeviceSortedRows rows_;   // a rebuild's order and rows
  DeviceBytes slot_of_id_;  // and its slot_of_id
};

}  // namespace

std::string device_names();

std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend() {
  return std::make_shared<DeviceSpringMass>("cuda: " + device_names());
}

}  // namespace cascade::gpu::cuda
