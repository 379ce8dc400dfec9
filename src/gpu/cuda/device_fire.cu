// Seed 000's fire particles on a CUDA device (FireBackend, models/fire_backend.hpp): memory,
// copies and launches only. Every thread runs one of models/fire_bodies.hpp's bodies — the
// functions FireSystem::step's own loop runs — then the living particles are kept in order (a
// scan of the keep flags and a scatter), the births the host drew are appended, and every 16
// steps the particles are sorted into grid order (keys, CUB's stable radix sort, a gather). The
// arrays are double-buffered and grow as particles are born (by half again: few reallocations).
// The air's curl noise takes CUDA's cos (docs/gpu.md).
#include <cuda_runtime.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "cascade/models/fire_backend.hpp"
#include "device_mirror.cuh"
#include "grid_kernels.cuh"

namespace cascade::gpu::cuda {

namespace {

constexpr int kArrays = 12;  // x … az, temperature, age, lifetime

// One set of the particles' arrays on the device, by value for the kernels.
struct FireArrays {
  double* a[kArrays];
  std::uint32_t* id;
};

models::FireView with_arrays(models::FireView v, const FireArrays& d, std::uint32_t n, const models::FireMode* modes) {
  v.n = n;
  v.p = {d.a[0], d.a[1], d.a[2], d.a[3], d.a[4], d.a[5], d.a[6], d.a[7], d.a[8]};
  v.temperature = d.a[9], v.age = d.a[10], v.lifetime = d.a[11], v.id = d.id;
  v.modes = modes, v.field = nullptr;
  return v;
}

__global__ void move_kernel(models::FireView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) models::fire_move(i, v);
}

// The fates: keep[i] (keep[n] = 0 for the scan's total) and the first slot that is not finite.
__global__ void fate_kernel(models::FireView v, std::uint32_t* keep, unsigned long long* first_bad) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i == v.n) keep[i] = 0;
  if (i >= v.n) return;
  const models::FireFate f = models::fire_fate(i, v);
  keep[i] = f.keep ? 1u : 0u;
  if (!f.finite) atomicMin(first_bad, static_cast<unsigned long long>(i));
}

__global__ void scatter_kernel(FireArrays from, FireArrays to, const std::uint32_t* keep, const std::uint32_t* at, std::uint32_t n) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n || !keep[i]) return;
  for (int a = 0; a < kArrays; ++a) to.a[a][at[i]] = from.a[a][i];
  to.id[at[i]] = from.id[i];
}

__global__ void gather_all_kernel(FireArrays from, FireArrays to, const std::uint32_t* order, std::uint32_t n) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s >= n) return;
  for (int a = 0; a < kArrays; ++a) to.a[a][s] = from.a[a][order[s]];
  to.id[s] = from.id[order[s]];
}

class DeviceFire final : public models::FireBackend {
 public:
  explicit DeviceFire(std::string name) : name_(std::move(name)) {
    check(cudaStreamCreate(&stream_), "stream");
    check(cudaMalloc(&scalars_, 8 * sizeof(unsigned long long)), "allocate");
  }
  ~DeviceFire() override {
    cudaFree(scalars_);
    cudaStreamDestroy(stream_);
  }
  DeviceFire(const DeviceFire&) = delete;
  DeviceFire& operator=(const DeviceFire&) = delete;

  [[nodiscard]] const char* name() const override { return name_.c_str(); }
  [[nodiscard]] std::uint32_t size() const override { return n_; }

  void upload(const models::FireView& host) override {
    modes_.reserve(host.mode_count * sizeof(models::FireMode));
    if (host.mode_count > 0)
      check(cudaMemcpyAsync(modes_.p, host.modes, host.mode_count * sizeof(models::FireMode), cudaMemcpyHostToDevice, stream_), "modes");
    n_ = 0;
    grow(host.n);
    copy_in(host, 0);
    n_ = host.n;
    check(cudaStreamSynchronize(stream_), "upload");
  }

  void download(const models::FireView& host) override {
    const FireArrays d = arrays(cur_);
    const double* to[kArrays] = {host.p.x, host.p.y, host.p.z, host.p.vx, host.p.vy, host.p.vz, host.p.ax, host.p.ay, host.p.az,
                                 host.temperature, host.age, host.lifetime};
    for (int a = 0; a < kArrays; ++a)
      if (n_ > 0) check(cudaMemcpyAsync(const_cast<double*>(to[a]), d.a[a], n_ * sizeof(double), cudaMemcpyDeviceToHost, stream_), "download");
    if (n_ > 0) check(cudaMemcpyAsync(host.id, d.id, n_ * sizeof(std::uint32_t), cudaMemcpyDeviceToHost, stream_), "download");
    check(cudaStreamSynchronize(stream_), "download");
  }

  std::size_t move(const models::FireView& step) override {
    const std::uint32_t n = n_;
    if (n == 0) return 0;
    const models::FireView v = with_arrays(step, arrays(cur_), n, static_cast<const models::FireMode*>(modes_.p));
    move_kernel<<<blocks_for(n), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "moves");
    const unsigned long long none = n;
    check(cudaMemcpyAsync(scalars_, &none, sizeof none, cudaMemcpyHostToDevice, stream_), "fates");
    keep_.reserve((std::size_t{n} + 1) * sizeof(std::uint32_t)), at_.reserve((std::size_t{n} + 1) * sizeof(std::uint32_t));
    auto* keep = static_cast<std::uint32_t*>(keep_.p);
    auto* at = static_cast<std::uint32_t*>(at_.p);
    fate_kernel<<<blocks_for(std::size_t{n} + 1), kBlock, 0, stream_>>>(v, keep, scalars_);
    check(cudaGetLastError(), "fates");
    std::size_t bytes = 0;
    check(cub::DeviceScan::ExclusiveSum(nullptr, bytes, keep, at, n + 1, stream_), "scan size");
    temp_.reserve(bytes);
    bytes = temp_.capacity;
    check(cub::DeviceScan::ExclusiveSum(temp_.p, bytes, keep, at, n + 1, stream_), "scan");
    unsigned long long bad = 0;
    std::uint32_t kept = 0;
    check(cudaMemcpyAsync(&bad, scalars_, sizeof bad, cudaMemcpyDeviceToHost, stream_), "fates");
    check(cudaMemcpyAsync(&kept, at + n, sizeof kept, cudaMemcpyDeviceToHost, stream_), "fates");
    check(cudaStreamSynchronize(stream_), "fates");
    if (bad < n) return static_cast<std::size_t>(bad);
    scatter_kernel<<<blocks_for(n), kBlock, 0, stream_>>>(arrays(cur_), arrays(cur_ ^ 1), keep, at, n);
    check(cudaGetLastError(), "compaction");
    cur_ ^= 1;
    n_ = kept;
    return n;
  }

  void append(const models::FireView& born) override {
    grow(n_ + born.n);
    copy_in(born, n_);
    n_ += born.n;
    check(cudaStreamSynchronize(stream_), "births");  // (the host's staging may change after this)
  }

  void bounds(double lo[3], double hi[3]) override {
    const FireArrays d = arrays(cur_);
    device_bounds(d.a[0], d.a[1], d.a[2], n_, scalars_, stream_, lo, hi);
  }

  void sort(const GridLayout& layout) override {
    const std::uint32_t n = n_;
    if (n == 0) return;
    const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
    for (DeviceBytes* b : {&key_, &index_, &sorted_key_, &order_}) b->reserve(std::size_t{n} * sizeof(std::uint32_t));
    auto* key = static_cast<std::uint32_t*>(key_.p);
    auto* index = static_cast<std::uint32_t*>(index_.p);
    auto* sorted_key = static_cast<std::uint32_t*>(sorted_key_.p);
    auto* order = static_cast<std::uint32_t*>(order_.p);
    const FireArrays d = arrays(cur_);
    keys_kernel<<<blocks_for(n), kBlock, 0, stream_>>>(layout, d.a[0], d.a[1], d.a[2], n, key, index);
    check(cudaGetLastError(), "keys");
    radix_sort_pairs(key, sorted_key, index, order, n, cells, temp_, stream_);
    gather_all_kernel<<<blocks_for(n), kBlock, 0, stream_>>>(d, arrays(cur_ ^ 1), order, n);
    check(cudaGetLastError(), "gather");
    cur_ ^= 1;
  }

 private:
  // Both sets of arrays hold at least `n` particles; the current set's first n_ are kept.
  void grow(std::uint32_t n) {
    if (n <= capacity_) return;
    const std::size_t want = std::size_t{n} + n / 2;
    for (int set = 0; set < 2; ++set) {
      for (int a = 0; a < kArrays; ++a) regrow(data_[set][a], want * sizeof(double), set == cur_ ? n_ * sizeof(double) : 0);
      regrow(id_[set], want * sizeof(std::uint32_t), set == cur_ ? n_ * sizeof(std::uint32_t) : 0);
    }
    capacity_ = static_cast<std::uint32_t>(want);
  }
  // A buffer of `bytes` with the first `keep` bytes of the old one.
  void regrow(DeviceBytes& b, std::size_t bytes, std::size_t keep) {
    DeviceBytes bigger;
    bigger.reserve(bytes);
    if (keep > 0) check(cudaMemcpyAsync(bigger.p, b.p, keep, cudaMemcpyDeviceToDevice, stream_), "grow");
    check(cudaStreamSynchronize(stream_), "grow");
    b = std::move(bigger);
  }
  FireArrays arrays(int set) {
    FireArrays d{};
    for (int a = 0; a < kArrays; ++a) d.a[a] = static_cast<double*>(data_[set][a].p);
    d.id = static_cast<std::uint32_t*>(id_[set].p);
    return d;
  }
  // The host view's particles into the current set from slot `at` on.
  void copy_in(const models::FireView& host, std::uint32_t at) {
    const FireArrays d = arrays(cur_);
    const double* from[kArrays] = {host.p.x, host.p.y, host.p.z, host.p.vx, host.p.vy, host.p.vz, host.p.ax, host.p.ay, host.p.az,
                                   host.temperature, host.age, host.lifetime};
    if (host.n == 0) return;
    for (int a = 0; a < kArrays; ++a)
      check(cudaMemcpyAsync(d.a[a] + at, from[a], host.n * sizeof(double), cudaMemcpyHostToDevice, stream_), "copy in");
    check(cudaMemcpyAsync(d.id + at, host.id, host.n * sizeof(std::uint32_t), cudaMemcpyHostToDevice, stream_), "copy in");
  }

  std::string name_;
  cudaStream_t stream_{};
  unsigned long long* scalars_ = nullptr;  // the first bad slot; the bounds' six numbers
  DeviceBytes data_[2][kArrays], id_[2];
  int cur_ = 0;
  std::uint32_t n_ = 0, capacity_ = 0;
  DeviceBytes modes_, keep_, at_, key_, index_, sorted_key_, order_, temp_;
};

}  // namespace

std::string device_names();

std::shared_ptr<models::FireBackend> make_fire_backend() { return std::make_shared<DeviceFire>("cuda: " + device_names()); }

}  // namespace cascade::gpu::cuda
