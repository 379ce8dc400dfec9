// The weakly compressible SPH step on a CUDA device (SphBackend, models/sph_backend.hpp), the sort
// into grid order, the Verlet rows and the wall rows included: memory, copies and launches only.
// Every thread runs one of models/sph_bodies.hpp's bodies — the functions the gpu-host tests run,
// with the pair terms the CPU's SIMD loops run — so the device sums in the CPU's order. The
// walls' densities use CUDA's pow (1e-12 relative is asked there, docs/gpu.md).
#include <cuda_runtime.h>

#include <cstdint>
#include <memory>
#include <string>

#include "cascade/core/csr_bodies.hpp"
#include "cascade/models/sph_backend.hpp"
#include "device_mirror.cuh"
#include "model_kernels.cuh"

namespace cascade::gpu::cuda {

namespace {

struct Gravity {
  double g[3];
};

__global__ void density_kernel(models::SphView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) models::sph_density(i, v);
}

__global__ void wall_pressure_kernel(models::SphView v, Gravity g) {
  const std::uint32_t q = blockIdx.x * blockDim.x + threadIdx.x;
  if (q < v.nb) models::sph_wall_pressure(q, v, g.g);
}

__global__ void acceleration_kernel(models::SphView v, Gravity g) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) models::sph_acceleration(i, v, g.g);
}

// The wall rows: counts (count[n] = 0 for the scan's total), then the rows, then each entry's row.
__global__ void wall_count_kernel(models::SphView v, std::uint32_t* count) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) count[i] = models::sph_count_wall_row(i, v);
  if (i == v.n) count[i] = 0;
}

__global__ void wall_write_kernel(models::SphView v, std::uint32_t* fb_begin, std::uint32_t* fb_index, std::uint32_t* row_of_entry) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= v.n) return;
  models::sph_write_wall_row(i, v, fb_index + fb_begin[i]);
  entry_rows(i, fb_begin, row_of_entry);
}

__global__ void column_start_kernel(std::uint32_t nb, const std::uint32_t* sorted_column, std::uint32_t entries,
                                    std::uint32_t* bf_begin) {
  const std::uint32_t q = blockIdx.x * blockDim.x + threadIdx.x;
  if (q <= nb) bf_begin[q] = column_start(q, sorted_column, entries);
}

class DeviceSph final : public models::SphBackend {
 public:
  explicit DeviceSph(std::string name) : name_(std::move(name)) { check(cudaStreamCreate(&stream_), "stream"); }
  ~DeviceSph() override { cudaStreamDestroy(stream_); }
  DeviceSph(const DeviceSph&) = delete;
  DeviceSph& operator=(const DeviceSph&) = delete;

  [[nodiscard]] const char* name() const override { return name_.c_str(); }
  void upload(const models::SphView& host) override { mirror_.upload(host, for_each, stream_); }
  void download(const models::SphView& host) override { mirror_.download(host, for_each, stream_); }

  KickResult kick(const models::KickDriftConstants& k) override {
    return kick_model<KickResult>(mirror_.dev, k, reduction_, stream_);
  }

  void forces(const double g[3]) override {
    const models::SphView& v = mirror_.dev;
    const Gravity gravity{{g[0], g[1], g[2]}};
    if (v.n == 0) return;
    density_kernel<<<blocks_for(v.n), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "densities");
    if (v.nb > 0) wall_pressure_kernel<<<blocks_for(v.nb), kBlock, 0, stream_>>>(v, gravity);
    check(cudaGetLastError(), "wall pressures");
    acceleration_kernel<<<blocks_for(v.n), kBlock, 0, stream_>>>(v, gravity);
    check(cudaGetLastError(), "accelerations");
  }

  bool rebuild(const GridLayout& layout, double reach) override {
    // The fluid's order and rows (model_kernels.cuh), then the wall rows (count, scan, write,
    // each entry's row) and their transpose: CUB's stable radix sort of (column, row) pairs by
    // column, each boundary particle's start found by binary search.
    models::SphView& v = mirror_.dev;
    rows_.rebuild(v, layout, reach, stream_);
    const std::uint32_t n = v.n, nb = v.nb;
    constexpr std::size_t u32 = sizeof(std::uint32_t);
    count_.reserve((std::size_t{n} + 1) * u32), fb_begin_.reserve((std::size_t{n} + 1) * u32);
    bf_begin_.reserve((std::size_t{nb} + 1) * u32);
    auto* count = static_cast<std::uint32_t*>(count_.p);
    auto* fb_begin = static_cast<std::uint32_t*>(fb_begin_.p);
    wall_count_kernel<<<blocks_for(std::size_t{n} + 1), kBlock, 0, stream_>>>(v, count);
    check(cudaGetLastError(), "wall counts");
    const std::uint32_t entries = exclusive_scan(count, fb_begin, n, temp_, stream_);
    for (DeviceBytes* b : {&fb_index_, &row_of_entry_, &column_, &bf_index_}) b->reserve(std::size_t{entries} * u32);
    auto* fb_index = static_cast<std::uint32_t*>(fb_index_.p);
    auto* row_of_entry = static_cast<std::uint32_t*>(row_of_entry_.p);
    auto* column = static_cast<std::uint32_t*>(column_.p);
    auto* bf_index = static_cast<std::uint32_t*>(bf_index_.p);
    if (n > 0) wall_write_kernel<<<blocks_for(n), kBlock, 0, stream_>>>(v, fb_begin, fb_index, row_of_entry);
    check(cudaGetLastError(), "wall rows");
    radix_sort_pairs(fb_index, column, row_of_entry, bf_index, entries, nb, temp_, stream_);
    auto* bf_begin = static_cast<std::uint32_t*>(bf_begin_.p);
    column_start_kernel<<<blocks_for(std::size_t{nb} + 1), kBlock, 0, stream_>>>(nb, column, entries, bf_begin);
    check(cudaGetLastError(), "wall row starts");
    v.fb_begin = fb_begin, v.fb_index = fb_index, v.wall_entries = entries;
    v.bf_begin = bf_begin, v.bf_index = bf_index;
    return true;
  }

  void download_order(std::uint32_t* id, double* x0, double* y0, double* z0) override {
    download_model_order(mirror_.dev, id, x0, y0, z0, stream_);
  }

 private:
  static constexpr auto for_each = [](const auto& host, auto& dev, auto&& f) { models::for_each_array(host, dev, f); };
  std::string name_;
  cudaStream_t stream_{};
  KickReduction reduction_;
  Mirror<models::SphView> mirror_;
  DeviceSortedRows rows_;  // a rebuild's order and fluid rows; its wall rows and their scratch:
  DeviceBytes count_, fb_begin_, fb_index_, row_of_entry_, column_, bf_begin_, bf_index_, temp_;
};

}  // namespace

std::string device_names();

std::shared_ptr<models::SphBackend> make_sph_backend() { return std::make_shared<DeviceSph>("cuda: " + device_names()); }

}  // namespace cascade::gpu::cuda
