// The sphere DEM step on a CUDA device (StepBackend, dem/step_backend.hpp): memory, copies and
// launches only. Every thread runs one of dem/dem_bodies.hpp's bodies — the functions the CPU's
// pairs strategy and the gpu-host tests run — so the device does the CPU's arithmetic in the
// CPU's order (device code is compiled with --fmad=false).
#include <cuda_runtime.h>

#include <cstdint>
#include <memory>
#include <string>

#include "cascade/dem/step_backend.hpp"
#include "device_mirror.cuh"

namespace cascade::gpu::cuda {

namespace {

template <bool kSecond, bool kFirst, bool kWrap>
__global__ void kick_kernel(dem::StepView v, dem::KickConstants k, KickReduced* out) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  dem::KickOutcome o{false, false, 0.0};
  if (i < v.n) o = dem::kick_particle<kSecond, kFirst, kWrap>(i, v.p, k);
  reduce_kick(out, i, o.stop, o.outside, o.move2);
}

__global__ void pair_kernel(dem::StepView v) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < v.entries) dem::pair_entry<false>(k, v);
}

__global__ void sums_kernel(dem::StepView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) dem::particle_sums<false>(i, v);
}

class DeviceDem final : public StepBackend {
 public:
  explicit DeviceDem(std::string name) : name_(std::move(name)) {
    check(cudaStreamCreate(&stream_), "stream");
  }
  ~DeviceDem() override { cudaStreamDestroy(stream_); }
  DeviceDem(const DeviceDem&) = delete;
  DeviceDem& operator=(const DeviceDem&) = delete;

  [[nodiscard]] const char* name() const override { return name_.c_str(); }

  void upload(const dem::StepView& host) override {
    mirror_.upload(host, for_each, stream_);
    entry_.reserve(12 * sizeof(double) * std::size_t{host.entries});
    mirror_.dev.entry = static_cast<double*>(entry_.p);
    mirror_.dev.entry_dissipated = nullptr, mirror_.dev.dissipated = nullptr;  // no ledger on a backend
  }

  void download(const dem::StepView& host) override { mirror_.download(host, for_each, stream_); }

  KickResult kick(bool second_half, bool first_half, bool wrap, const dem::KickConstants& k) override {
    KickReduced* reduced = reduction_.reset(mirror_.dev.n, stream_);
    const unsigned blocks = blocks_for(mirror_.dev.n);
    const dem::StepView& v = mirror_.dev;
    if (blocks > 0) {
      if (second_half && first_half)
        wrap ? kick_kernel<true, true, true><<<blocks, kBlock, 0, stream_>>>(v, k, reduced)
             : kick_kernel<true, true, false><<<blocks, kBlock, 0, stream_>>>(v, k, reduced);
      else if (second_half)
        wrap ? kick_kernel<true, false, true><<<blocks, kBlock, 0, stream_>>>(v, k, reduced)
             : kick_kernel<true, false, false><<<blocks, kBlock, 0, stream_>>>(v, k, reduced);
      else
        wrap ? kick_kernel<false, true, true><<<blocks, kBlock, 0, stream_>>>(v, k, reduced)
             : kick_kernel<false, true, false><<<blocks, kBlock, 0, stream_>>>(v, k, reduced);
      check(cudaGetLastError(), "kick");
    }
    KickResult r{};
    reduction_.read(stream_, r.blown, r.outside, r.max_move2);
    return r;
  }

  void forces() override {
    if (mirror_.dev.entries > 0) pair_kernel<<<blocks_for(mirror_.dev.entries), kBlock, 0, stream_>>>(mirror_.dev);
    check(cudaGetLastError(), "pairs");
    if (mirror_.dev.n > 0) sums_kernel<<<blocks_for(mirror_.dev.n), kBlock, 0, stream_>>>(mirror_.dev);
    check(cudaGetLastError(), "sums");
  }

 private:
  std::string name_;
  cudaStream_t stream_{};
  KickReduction reduction_;
  static constexpr auto for_each = [](const auto& host, auto& dev, auto&& f) { dem::for_each_array(host, dev, f); };
  Mirror<dem::StepView> mirror_;
  DeviceBytes entry_;
};

}  // namespace

std::string device_names();

std::shared_ptr<StepBackend> make_dem_backend() { return std::make_shared<DeviceDem>("cuda: " + device_names()); }

}  // namespace cascade::gpu::cuda
