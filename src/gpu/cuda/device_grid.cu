// DeviceGrid's launches, memory and streams (device_grid.hpp). The per-element work is
// grid/grid_bodies.hpp's, the same functions the gpu-host tests run on the CPU.
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cuda_runtime.h>

#include <string>

#include "cascade/core/error.hpp"
#include "cascade/gpu/device_grid.hpp"
#include "grid_kernels.cuh"

namespace cascade::gpu {

namespace {

void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw Error(std::string("CUDA: ") + what + ": " + cudaGetErrorString(e));
}

// A device array that grows to the largest size asked and is then reused.
template <class T>
struct DeviceArray {
  T* p = nullptr;
  std::size_t capacity = 0;
  void reserve(std::size_t n, const char* what) {
    if (n <= capacity) return;
    if (p) cudaFree(p);
    p = nullptr, capacity = 0;
    check(cudaMalloc(&p, (n > 0 ? n : 1) * sizeof(T)), what);
    capacity = n;
  }
  ~DeviceArray() {
    if (p) cudaFree(p);
  }
};

constexpr unsigned kBlock = 256;
unsigned blocks_for(std::size_t n) { return static_cast<unsigned>((n + kBlock - 1) / kBlock); }

__global__ void gather_kernel(const std::uint32_t* order, const double* x, const double* y, const double* z, std::uint32_t n,
                              double* sx, double* sy, double* sz) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s >= n) return;
  const std::uint32_t i = order[s];
  sx[s] = x[i], sy[s] = y[i], sz[s] = z[i];
}


}  // namespace

struct DeviceGrid::Buffers {
  std::size_t n = 0, pairs = 0;
  DeviceArray<double> x, y, z, sx, sy, sz;
  DeviceArray<std::uint32_t> key, index, sorted_key, order, first, last, count, offset, partner;
  DeviceArray<unsigned char> temp;
  cudaStream_t stream{};
  cudaEvent_t start{}, stop{};
  Buffers() {
    check(cudaStreamCreate(&stream), "stream");
    check(cudaEventCreate(&start), "event");
    check(cudaEventCreate(&stop), "event");
  }
  ~Buffers() {
    cudaEventDestroy(start);
    cudaEventDestroy(stop);
    cudaStreamDestroy(stream);
  }
};

DeviceGrid::DeviceGrid() : b_(std::make_unique<Buffers>()) {}
DeviceGrid::~DeviceGrid() = default;

std::size_t DeviceGrid::size() const { return b_->n; }
std::size_t DeviceGrid::pair_count() const { return b_->pairs; }

void DeviceGrid::build(const double* x, const double* y, const double* z, std::size_t n, const GridLayout& layout,
                       double cutoff) {
  if (n >= 0xffffffffu) throw Error("DeviceGrid: more than 2^32 - 1 particles");
  Buffers& b = *b_;
  b.n = n;
  for (auto* a : {&b.x, &b.y, &b.z}) a->reserve(b.n, "positions");
  const std::size_t bytes = b.n * sizeof(double);
  check(cudaMemcpyAsync(b.x.p, x, bytes, cudaMemcpyHostToDevice, b.stream), "copy x");
  check(cudaMemcpyAsync(b.y.p, y, bytes, cudaMemcpyHostToDevice, b.stream), "copy y");
  check(cudaMemcpyAsync(b.z.p, z, bytes, cudaMemcpyHostToDevice, b.stream), "copy z");
  rebuild_on_device(layout, cutoff);
}

double DeviceGrid::rebuild_on_device(const GridLayout& layout, double cutoff) {
  Buffers& b = *b_;
  const std::uint32_t n = static_cast<std::uint32_t>(b.n);
  const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
  for (auto* a : {&b.key, &b.index, &b.sorted_key, &b.order}) a->reserve(b.n, "keys");
  for (auto* a : {&b.sx, &b.sy, &b.sz}) a->reserve(b.n, "sorted positions");
  for (auto* a : {&b.first, &b.last}) a->reserve(cells, "cell bounds");
  for (auto* a : {&b.count, &b.offset}) a->reserve(b.n + 1, "partner counts");
  // CUB's scratch for the sort and the scan: the larger of the two.
  std::size_t sort_bytes = 0, scan_bytes = 0;
  int key_bits = 1;
  while (key_bits < 32 && (std::size_t{1} << key_bits) < cells) ++key_bits;
  check(cub::DeviceRadixSort::SortPairs(nullptr, sort_bytes, b.key.p, b.sorted_key.p, b.index.p, b.order.p, n, 0, key_bits,
                                        b.stream),
        "sort size");
  check(cub::DeviceScan::ExclusiveSum(nullptr, scan_bytes, b.count.p, b.offset.p, n + 1, b.stream), "scan size");
  b.temp.reserve(sort_bytes > scan_bytes ? sort_bytes : scan_bytes, "scratch");

  check(cudaEventRecord(b.start, b.stream), "event");
  cuda::keys_kernel<<<blocks_for(n), kBlock, 0, b.stream>>>(layout, b.x.p, b.y.p, b.z.p, n, b.key.p, b.index.p);
  check(cudaGetLastError(), "keys");
  std::size_t bytes = b.temp.capacity;
  check(cub::DeviceRadixSort::SortPairs(b.temp.p, bytes, b.key.p, b.sorted_key.p, b.index.p, b.order.p, n, 0, key_bits,
                                        b.stream),
        "sort");
  gather_kernel<<<blocks_for(n), kBlock, 0, b.stream>>>(b.order.p, b.x.p, b.y.p, b.z.p, n, b.sx.p, b.sy.p, b.sz.p);
  check(cudaGetLastError(), "gather");
  check(cudaMemsetAsync(b.first.p, 0xff, cells * sizeof(std::uint32_t), b.stream), "clear first");
  check(cudaMemsetAsync(b.last.p, 0xff, cells * sizeof(std::uint32_t), b.stream), "clear last");
  cuda::bounds_kernel<<<blocks_for(n), kBlock, 0, b.stream>>>(b.sorted_key.p, n, b.first.p, b.last.p);
  check(cudaGetLastError(), "bounds");
  const GridView view{layout, b.first.p, b.last.p, b.sx.p, b.sy.p, b.sz.p, n};
  const double cutoff2 = cutoff * cutoff;
  cuda::count_kernel<false><<<blocks_for(std::size_t{n} + 1), kBlock, 0, b.stream>>>(view, cutoff2, b.count.p);
  check(cudaGetLastError(), "count");
  bytes = b.temp.capacity;
  check(cub::DeviceScan::ExclusiveSum(b.temp.p, bytes, b.count.p, b.offset.p, n + 1, b.stream), "scan");
  std::uint32_t total = 0;
  check(cudaMemcpyAsync(&total, b.offset.p + n, sizeof total, cudaMemcpyDeviceToHost, b.stream), "pair count");
  check(cudaStreamSynchronize(b.stream), "pair count");
  b.pairs = total;
  b.partner.reserve(total, "partners");
  cuda::write_kernel<false><<<blocks_for(n), kBlock, 0, b.stream>>>(view, cutoff2, b.offset.p, b.partner.p);
  check(cudaGetLastError(), "write");
  check(cudaEventRecord(b.stop, b.stream), "event");
  check(cudaEventSynchronize(b.stop), "build");
  float ms = 0;
  check(cudaEventElapsedTime(&ms, b.start, b.stop), "timing");
  return 1e-3 * ms;
}

void DeviceGrid::download(std::vector<std::uint32_t>& order, std::vector<std::uint32_t>& offset,
                          std::vector<std::uint32_t>& partner) const {
  const Buffers& b = *b_;
  order.resize(b.n), offset.resize(b.n + 1), partner.resize(b.pairs);
  check(cudaMemcpy(order.data(), b.order.p, b.n * sizeof(std::uint32_t), cudaMemcpyDeviceToHost), "copy order");
  check(cudaMemcpy(offset.data(), b.offset.p, (b.n + 1) * sizeof(std::uint32_t), cudaMemcpyDeviceToHost), "copy offsets");
  check(cudaMemcpy(partner.data(), b.partner.p, b.pairs * sizeof(std::uint32_t), cudaMemcpyDeviceToHost), "copy partners");
}

}  // namespace cascade::gpu
