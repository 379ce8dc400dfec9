// The spring-mass step on a CUDA device (SpringMassBackend, models/spring_mass_backend.hpp):
// memory, copies and launches only. Every thread runs one of models/spring_mass_bodies.hpp's
// bodies — the functions SpringMassSystem's own loop and the gpu-host tests run, and the law
// its SIMD contact loop runs — so the device does the CPU's arithmetic in the CPU's order.
#include <cuda_runtime.h>

#include <cstdint>
#include <memory>
#include <string>

#include "cascade/models/spring_mass_backend.hpp"
#include "device_mirror.cuh"

namespace cascade::gpu::cuda {

namespace {

__global__ void kick_kernel(models::SpringMassView v, models::KickDriftConstants k, KickReduced* out) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  bool wrong = false;
  double move2 = 0.0;
  if (i < v.n) {
    wrong = models::kick_drift_particle(i, v.p, k);
    const double* now[3] = {v.p.x, v.p.y, v.p.z};
    const double* ref[3] = {v.x0, v.y0, v.z0};
    move2 = models::moved2(i, now, ref, v.period);
  }
  reduce_kick(out, i, wrong, false, move2);
}

__global__ void own_kernel(models::SpringMassView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) models::spring_mass_own(i, v);
}

__global__ void contacts_kernel(models::SpringMassView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) models::spring_mass_contacts(i, v);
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
    const models::SpringMassView& v = mirror_.dev;
    KickReduced* reduced = reduction_.reset(v.n, stream_);
    if (v.n > 0) kick_kernel<<<blocks_for(v.n), kBlock, 0, stream_>>>(v, k, reduced);
    check(cudaGetLastError(), "kick");
    KickResult r{};
    std::size_t unused = 0;
    reduction_.read(stream_, r.wrong, unused, r.max_move2);
    return r;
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
};

}  // namespace

std::string device_names();

std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend() {
  return std::make_shared<DeviceSpringMass>("cuda: " + device_names());
}

}  // namespace cascade::gpu::cuda
