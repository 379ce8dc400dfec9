// The spring-mass step on a CUDA device (SpringMassBackend, models/spring_mass_backend.hpp), the
// sort into grid order and the Verlet list included: memory, copies and launches only. Every thread runs one of models/spring_mass_bodies.hpp's
// bodies — the functions SpringMassSystem's own loop and the gpu-host tests run, and the law
// its SIMD contact loop runs — so the device does the CPU's arithmetic in the CPU's order.
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cuda_runtime.h>

#include <cstdint>
#include <memory>
#include <string>

#include "cascade/models/spring_mass_backend.hpp"
#include "device_mirror.cuh"
#include "grid_kernels.cuh"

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

// The sort's gather of one array, and the ids' scatter into slot_of_id.
template <class T>
__global__ void gather_kernel(const std::uint32_t* order, const T* from, T* to, std::uint32_t n) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s < n) to[s] = from[order[s]];
}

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
    const models::SpringMassView& v = mirror_.dev;
    KickReduced* reduced = reduction_.reset(v.n, stream_);
    if (v.n > 0) kick_kernel<<<blocks_for(v.n), kBlock, 0, stream_>>>(v, k, reduced);
    check(cudaGetLastError(), "kick");
    KickResult r{};
    std::size_t unused = 0;
    reduction_.read(stream_, r.wrong, unused, r.max_move2);
    return r;
  }

  bool rebuild(const GridLayout& layout, double reach) override {
    // SortedNeighbors::rebuild on the device: keys, CUB's stable radix sort, every array
    // gathered into the new order, the cells' bounds, the full rows (count, scan, write), the
    // list's positions, slot_of_id. The view then points at what this made.
    models::SpringMassView& v = mirror_.dev;
    const std::uint32_t n = v.n;
    const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
    constexpr std::size_t u32 = sizeof(std::uint32_t);
    for (DeviceBytes* b : {&key_, &index_, &sorted_key_, &order_, &count_, &slot_of_id_}) b->reserve((n + 1) * u32);
    for (DeviceBytes& b : id_) b.reserve(n * u32);
    for (DeviceBytes& b : ref_) b.reserve(n * sizeof(double));
    scratch_.reserve(n * sizeof(double));
    row_begin_.reserve((n + 1) * u32);
    first_.reserve(cells * u32), last_.reserve(cells * u32);
    auto* key = static_cast<std::uint32_t*>(key_.p);
    auto* index = static_cast<std::uint32_t*>(index_.p);
    auto* sorted_key = static_cast<std::uint32_t*>(sorted_key_.p);
    auto* order = static_cast<std::uint32_t*>(order_.p);
    auto* count = static_cast<std::uint32_t*>(count_.p);
    auto* row_begin = static_cast<std::uint32_t*>(row_begin_.p);
    int key_bits = 1;
    while (key_bits < 32 && (std::size_t{1} << key_bits) < cells) ++key_bits;
    std::size_t sort_bytes = 0, scan_bytes = 0;
    check(cub::DeviceRadixSort::SortPairs(nullptr, sort_bytes, key, sorted_key, index, order, n, 0, key_bits, stream_), "sort size");
    check(cub::DeviceScan::ExclusiveSum(nullptr, scan_bytes, count, row_begin, n + 1, stream_), "scan size");
    temp_.reserve(sort_bytes > scan_bytes ? sort_bytes : scan_bytes);
    const unsigned blocks = blocks_for(n);
    keys_kernel<<<blocks, kBlock, 0, stream_>>>(layout, v.p.x, v.p.y, v.p.z, n, key, index);
    check(cudaGetLastError(), "keys");
    std::size_t bytes = temp_.capacity;
    check(cub::DeviceRadixSort::SortPairs(temp_.p, bytes, key, sorted_key, index, order, n, 0, key_bits, stream_), "sort");
    auto* scratch = static_cast<double*>(scratch_.p);
    for (double* a : {v.p.x, v.p.y, v.p.z, v.p.vx, v.p.vy, v.p.vz, v.p.ax, v.p.ay, v.p.az}) {
      gather_kernel<<<blocks, kBlock, 0, stream_>>>(order, a, scratch, n);
      check(cudaMemcpyAsync(a, scratch, n * sizeof(double), cudaMemcpyDeviceToDevice, stream_), "gather");
    }
    auto* id = static_cast<std::uint32_t*>(id_[next_id_].p);
    gather_kernel<<<blocks, kBlock, 0, stream_>>>(order, v.id, id, n);  // (the other buffer: the old ids stay readable)
    check(cudaGetLastError(), "gather");
    next_id_ ^= 1;
    check(cudaMemsetAsync(first_.p, 0xff, cells * u32, stream_), "clear first");
    check(cudaMemsetAsync(last_.p, 0xff, cells * u32, stream_), "clear last");
    bounds_kernel<<<blocks, kBlock, 0, stream_>>>(sorted_key, n, static_cast<std::uint32_t*>(first_.p),
                                                  static_cast<std::uint32_t*>(last_.p));
    check(cudaGetLastError(), "bounds");
    const GridView grid{layout, static_cast<std::uint32_t*>(first_.p), static_cast<std::uint32_t*>(last_.p), v.p.x, v.p.y, v.p.z, n};
    const double reach2 = reach * reach;
    count_kernel<true><<<blocks_for(std::size_t{n} + 1), kBlock, 0, stream_>>>(grid, reach2, count);
    check(cudaGetLastError(), "count");
    bytes = temp_.capacity;
    check(cub::DeviceScan::ExclusiveSum(temp_.p, bytes, count, row_begin, n + 1, stream_), "scan");
    std::uint32_t entries = 0;
    check(cudaMemcpyAsync(&entries, row_begin + n, sizeof entries, cudaMemcpyDeviceToHost, stream_), "entries");
    check(cudaStreamSynchronize(stream_), "entries");
    partner_.reserve(std::size_t{entries} * u32);
    write_kernel<true><<<blocks, kBlock, 0, stream_>>>(grid, reach2, row_begin, static_cast<std::uint32_t*>(partner_.p));
    check(cudaGetLastError(), "rows");
    const double* now[3] = {v.p.x, v.p.y, v.p.z};
    for (int a = 0; a < 3; ++a)
      check(cudaMemcpyAsync(ref_[a].p, now[a], n * sizeof(double), cudaMemcpyDeviceToDevice, stream_), "list positions");
    slots_kernel<<<blocks, kBlock, 0, stream_>>>(id, n, static_cast<std::uint32_t*>(slot_of_id_.p));
    check(cudaGetLastError(), "slots");
    v.id = id, v.row_begin = row_begin, v.partner = static_cast<std::uint32_t*>(partner_.p), v.entries = entries;
    v.x0 = static_cast<double*>(ref_[0].p), v.y0 = static_cast<double*>(ref_[1].p), v.z0 = static_cast<double*>(ref_[2].p);
    v.slot_of_id = static_cast<std::uint32_t*>(slot_of_id_.p);
    return true;
  }

  void download_order(std::uint32_t* id, double* x0, double* y0, double* z0) override {
    const models::SpringMassView& v = mirror_.dev;
    check(cudaMemcpyAsync(id, v.id, v.n * sizeof(std::uint32_t), cudaMemcpyDeviceToHost, stream_), "ids");
    check(cudaMemcpyAsync(x0, v.x0, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream_), "list positions");
    check(cudaMemcpyAsync(y0, v.y0, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream_), "list positions");
    check(cudaMemcpyAsync(z0, v.z0, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream_), "list positions");
    check(cudaStreamSynchronize(stream_), "order");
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
  // What a rebuild here makes and its scratch (grown, then reused).
  DeviceBytes key_, index_, sorted_key_, order_, count_, row_begin_, partner_, first_, last_, slot_of_id_, scratch_, temp_;
  DeviceBytes id_[2], ref_[3];
  int next_id_ = 0;
};

}  // namespace

std::string device_names();

std::shared_ptr<models::SpringMassBackend> make_spring_mass_backend() {
  return std::make_shared<DeviceSpringMass>("cuda: " + device_names());
}

}  // namespace cascade::gpu::cuda
