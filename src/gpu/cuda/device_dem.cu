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

template <bool kLedger>
__global__ void pair_kernel(dem::StepView v) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < v.entries) dem::pair_entry<kLedger>(k, v);
}

template <bool kLedger>
__global__ void sums_kernel(dem::StepView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) dem::particle_sums<kLedger>(i, v);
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
    entry_dissipated_.reserve(sizeof(double) * std::size_t{host.entries});
    dissipated_.reserve(sizeof(double) * std::size_t{host.n});
    mirror_.dev.entry = static_cast<double*>(entry_.p);
    mirror_.dev.entry_dissipated = static_cast<double*>(entry_dissipated_.p);
    mirror_.dev.dissipated = static_cast<double*>(dissipated_.p);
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

  void forces(bool ledger) override {
    const dem::StepView& v = mirror_.dev;
    if (v.entries > 0)
      ledger ? pair_kernel<true><<<blocks_for(v.entries), kBlock, 0, stream_>>>(v)
             : pair_kernel<false><<<blocks_for(v.entries), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "pairs");
    if (v.n > 0)
      ledger ? sums_kernel<true><<<blocks_for(v.n), kBlock, 0, stream_>>>(v)
             : sums_kernel<false><<<blocks_for(v.n), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "sums");
  }

  void download_dissipated(double* dissipated) override {
    const dem::StepView& v = mirror_.dev;
    check(cudaMemcpyAsync(dissipated, v.dissipated, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream_), "ledger");
    check(cudaStreamSynchronize(stream_), "ledger");
  }

  // The list's rebuild has no launches here yet: the system downloads and rebuilds on the host.
  [[nodiscard]] bool can_rebuild() const override { return false; }
  void bounds(double*, double*) override { throw Error("CUDA: the DEM list is rebuilt on the host"); }
  void rebuild(const GridLayout&, double, double) override { throw Error("CUDA: the DEM list is rebuilt on the host"); }
  ListSizes list_sizes() override { throw Error("CUDA: the DEM list is rebuilt on the host"); }
  void download_list(const dem::StepView&) override { throw Error("CUDA: the DEM list is rebuilt on the host"); }

 private:
  std::string name_;
  cudaStream_t stream_{};
  KickReduction reduction_;
  static constexpr auto for_each = [](const auto& host, auto& dev, auto&& f) { dem::for_each_array(host, dev, f); };
  Mirror<dem::StepView> mirror_;
  DeviceBytes entry_, entry_dissipated_, dissipated_;
};

}  // namespace

std::string device_names();

std::shared_ptr<StepBackend> make_dem_backend() { return std::make_shared<DeviceDem>("cuda: " + device_names()); }

}  // namespace cascade::gpu::cuda
