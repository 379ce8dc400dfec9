// The sphere DEM step on a CUDA device (StepBackend, dem/step_backend.hpp): memory, copies and
// launches only. Every thread runs one of dem/dem_bodies.hpp's bodies — the functions the CPU's
// pairs strategy and the gpu-host tests run — so the device does the CPU's arithmetic in the
// CPU's order (device code is compiled with --fmad=false).
#include <cub/block/block_reduce.cuh>
#include <cuda_runtime.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/dem/step_backend.hpp"

namespace cascade::gpu::cuda {

namespace {

void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw Error(std::string("CUDA (sphere DEM): ") + what + ": " + cudaGetErrorString(e));
}

// Device bytes that grow to the largest size asked and are then reused.
struct DeviceBytes {
  void* p = nullptr;
  std::size_t capacity = 0;
  void reserve(std::size_t bytes) {
    if (bytes <= capacity) return;
    if (p) cudaFree(p);
    p = nullptr, capacity = 0;
    check(cudaMalloc(&p, bytes > 0 ? bytes : 1), "allocate");
    capacity = bytes;
  }
  DeviceBytes() = default;
  DeviceBytes(const DeviceBytes&) = delete;
  DeviceBytes& operator=(const DeviceBytes&) = delete;
  DeviceBytes(DeviceBytes&& o) noexcept : p(o.p), capacity(o.capacity) { o.p = nullptr, o.capacity = 0; }
  ~DeviceBytes() {
    if (p) cudaFree(p);
  }
};

constexpr unsigned kBlock = 256;
unsigned blocks_for(std::size_t n) { return static_cast<unsigned>((n + kBlock - 1) / kBlock); }

// The kick's reductions: the first slot that blew up, the first that left, the largest move (as
// the bits of a non-negative double, which order as the values do; NaN moves are left out, as
// std::max leaves them on the CPU).
struct Reduced {
  unsigned long long blown, outside, move2_bits;
};

struct Larger {
  __device__ unsigned long long operator()(unsigned long long a, unsigned long long b) const { return a > b ? a : b; }
};

template <bool kSecond, bool kFirst, bool kWrap>
__global__ void kick_kernel(dem::StepView v, dem::KickConstants k, Reduced* out) {
  using Reduce = cub::BlockReduce<unsigned long long, kBlock>;
  __shared__ typename Reduce::TempStorage temp;
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  unsigned long long move_bits = 0;
  if (i < v.n) {
    const dem::KickOutcome o = dem::kick_particle<kSecond, kFirst, kWrap>(i, v.p, k);
    if (o.stop) atomicMin(&out->blown, static_cast<unsigned long long>(i));
    if (o.outside) atomicMin(&out->outside, static_cast<unsigned long long>(i));
    if (o.move2 == o.move2) move_bits = static_cast<unsigned long long>(__double_as_longlong(o.move2));
  }
  const unsigned long long block_max = Reduce(temp).Reduce(move_bits, Larger{});
  if (threadIdx.x == 0) atomicMax(&out->move2_bits, block_max);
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
    check(cudaMalloc(&reduced_, sizeof(Reduced)), "allocate");
  }
  ~DeviceDem() override {
    cudaFree(reduced_);
    cudaStreamDestroy(stream_);
  }
  DeviceDem(const DeviceDem&) = delete;
  DeviceDem& operator=(const DeviceDem&) = delete;

  [[nodiscard]] const char* name() const override { return name_.c_str(); }

  void upload(const dem::StepView& host) override {
    dev_ = host;
    std::size_t q = 0;
    dem::for_each_array(host, dev_, [&](auto* from, auto*& to, std::size_t count, bool) {
      using T = std::remove_cv_t<std::remove_pointer_t<decltype(from)>>;
      if (q == buffers_.size()) buffers_.emplace_back();
      DeviceBytes& b = buffers_[q++];
      b.reserve(count * sizeof(T));
      if (count > 0) check(cudaMemcpyAsync(b.p, from, count * sizeof(T), cudaMemcpyHostToDevice, stream_), "upload");
      to = static_cast<T*>(b.p);
    });
    entry_.reserve(12 * sizeof(double) * std::size_t{host.entries});
    dev_.entry = static_cast<double*>(entry_.p);
    dev_.entry_dissipated = nullptr, dev_.dissipated = nullptr;  // no ledger on a backend
    check(cudaStreamSynchronize(stream_), "upload");  // the host's arrays may change after this
  }

  void download(const dem::StepView& host) override {
    dem::for_each_array(host, dev_, [&](auto* to, auto* from, std::size_t count, bool changes) {
      using T = std::remove_pointer_t<decltype(to)>;
      if constexpr (!std::is_const_v<T>)
        if (changes && count > 0)
          check(cudaMemcpyAsync(to, from, count * sizeof(T), cudaMemcpyDeviceToHost, stream_), "download");
    });
    check(cudaStreamSynchronize(stream_), "download");
  }

  KickResult kick(bool second_half, bool first_half, bool wrap, const dem::KickConstants& k) override {
    const Reduced start{dev_.n, dev_.n, 0};
    check(cudaMemcpyAsync(reduced_, &start, sizeof start, cudaMemcpyHostToDevice, stream_), "kick");
    const unsigned blocks = blocks_for(dev_.n);
    if (blocks > 0) {
      if (second_half && first_half)
        wrap ? kick_kernel<true, true, true><<<blocks, kBlock, 0, stream_>>>(dev_, k, reduced_)
             : kick_kernel<true, true, false><<<blocks, kBlock, 0, stream_>>>(dev_, k, reduced_);
      else if (second_half)
        wrap ? kick_kernel<true, false, true><<<blocks, kBlock, 0, stream_>>>(dev_, k, reduced_)
             : kick_kernel<true, false, false><<<blocks, kBlock, 0, stream_>>>(dev_, k, reduced_);
      else
        wrap ? kick_kernel<false, true, true><<<blocks, kBlock, 0, stream_>>>(dev_, k, reduced_)
             : kick_kernel<false, true, false><<<blocks, kBlock, 0, stream_>>>(dev_, k, reduced_);
      check(cudaGetLastError(), "kick");
    }
    Reduced r{};
    check(cudaMemcpyAsync(&r, reduced_, sizeof r, cudaMemcpyDeviceToHost, stream_), "kick");
    check(cudaStreamSynchronize(stream_), "kick");
    double move2 = 0.0;
    std::memcpy(&move2, &r.move2_bits, sizeof move2);
    return {static_cast<std::size_t>(r.blown), static_cast<std::size_t>(r.outside), move2};
  }

  void forces() override {
    if (dev_.entries > 0) pair_kernel<<<blocks_for(dev_.entries), kBlock, 0, stream_>>>(dev_);
    check(cudaGetLastError(), "pairs");
    if (dev_.n > 0) sums_kernel<<<blocks_for(dev_.n), kBlock, 0, stream_>>>(dev_);
    check(cudaGetLastError(), "sums");
  }

 private:
  std::string name_;
  cudaStream_t stream_{};
  Reduced* reduced_ = nullptr;
  dem::StepView dev_{};
  std::vector<DeviceBytes> buffers_;
  DeviceBytes entry_;
};

}  // namespace

std::string device_names();

std::shared_ptr<StepBackend> make_dem_backend() { return std::make_shared<DeviceDem>("cuda: " + device_names()); }

}  // namespace cascade::gpu::cuda
