// What the particle models' device backends share (device_spring_mass.cu, device_sph.cu): the
// kick pass and the rebuild of a model's grid order and full Verlet rows on the device. For a
// view with n, p, id, row_begin, partner, entries, x0, y0, z0 and period (models/*_bodies.hpp).
// Header of src/gpu/cuda only.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>

#include "cascade/models/model_bodies.hpp"
#include "device_mirror.cuh"
#include "grid_kernels.cuh"

namespace cascade::gpu::cuda {
namespace {  // (each .cu its own copy of the launches)

// kick_drift_particle and the move since the list, their reductions (device_mirror.cuh).
template <class View>
__global__ void model_kick_kernel(View v, models::KickDriftConstants k, KickReduced* out) {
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

// The sort's gather of one array.
template <class T>
__global__ void gather_kernel(const std::uint32_t* order, const T* from, T* to, std::uint32_t n) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s < n) to[s] = from[order[s]];
}

// One kick pass: the first wrong slot (n: none) and the largest squared move.
template <class Result, class View>
Result kick_model(const View& v, const models::KickDriftConstants& k, KickReduction& reduction, cudaStream_t stream) {
  KickReduced* reduced = reduction.reset(v.n, stream);
  if (v.n > 0) model_kick_kernel<<<blocks_for(v.n), kBlock, 0, stream>>>(v, k, reduced);
  check(cudaGetLastError(), "kick");
  Result r{};
  std::size_t unused = 0;
  reduction.read(stream, r.wrong, unused, r.max_move2);
  return r;
}

// SortedNeighbors::rebuild on the device: keys, CUB's stable radix sort, every particle array and
// the ids gathered into the new order, the cells' bounds, the full rows (count, scan, write), the
// list's positions. The view then points at what this made (grown, then reused: no allocation
// once the sizes have been seen).
class DeviceSortedRows {
 public:
  template <class View>
  void rebuild(View& v, const GridLayout& layout, double reach, cudaStream_t stream) {
    const std::uint32_t n = v.n;
    const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
    constexpr std::size_t u32 = sizeof(std::uint32_t);
    DeviceBytes* const per_slot[] = {&key_, &index_, &sorted_key_, &order_, &count_};
    for (DeviceBytes* b : per_slot) b->reserve((n + 1) * u32);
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
    const unsigned blocks = blocks_for(n);
    keys_kernel<<<blocks, kBlock, 0, stream>>>(layout, v.p.x, v.p.y, v.p.z, n, key, index);
    check(cudaGetLastError(), "keys");
    radix_sort_pairs(key, sorted_key, index, order, n, cells, temp_, stream);
    auto* scratch = static_cast<double*>(scratch_.p);
    double* const arrays[] = {v.p.x, v.p.y, v.p.z, v.p.vx, v.p.vy, v.p.vz, v.p.ax, v.p.ay, v.p.az};
    for (double* a : arrays) {
      gather_kernel<<<blocks, kBlock, 0, stream>>>(order, a, scratch, n);
      check(cudaMemcpyAsync(a, scratch, n * sizeof(double), cudaMemcpyDeviceToDevice, stream), "gather");
    }
    auto* id = static_cast<std::uint32_t*>(id_[next_id_].p);
    gather_kernel<<<blocks, kBlock, 0, stream>>>(order, v.id, id, n);  // (the other buffer: the old ids stay readable)
    check(cudaGetLastError(), "gather");
    next_id_ ^= 1;
    check(cudaMemsetAsync(first_.p, 0xff, cells * u32, stream), "clear first");
    check(cudaMemsetAsync(last_.p, 0xff, cells * u32, stream), "clear last");
    bounds_kernel<<<blocks, kBlock, 0, stream>>>(sorted_key, n, static_cast<std::uint32_t*>(first_.p),
                                                 static_cast<std::uint32_t*>(last_.p));
    check(cudaGetLastError(), "bounds");
    const GridView grid{layout, static_cast<std::uint32_t*>(first_.p), static_cast<std::uint32_t*>(last_.p), v.p.x, v.p.y, v.p.z, n};
    const double reach2 = reach * reach;
    count_kernel<true><<<blocks_for(std::size_t{n} + 1), kBlock, 0, stream>>>(grid, reach2, count);
    check(cudaGetLastError(), "count");
    const std::uint32_t entries = exclusive_scan(count, row_begin, n, temp_, stream);
    partner_.reserve(std::size_t{entries} * u32);
    write_kernel<true><<<blocks, kBlock, 0, stream>>>(grid, reach2, row_begin, static_cast<std::uint32_t*>(partner_.p));
    check(cudaGetLastError(), "rows");
    const double* now[3] = {v.p.x, v.p.y, v.p.z};
    for (int a = 0; a < 3; ++a)
      check(cudaMemcpyAsync(ref_[a].p, now[a], n * sizeof(double), cudaMemcpyDeviceToDevice, stream), "list positions");
    v.id = id, v.row_begin = row_begin, v.partner = static_cast<std::uint32_t*>(partner_.p), v.entries = entries;
    v.x0 = static_cast<double*>(ref_[0].p), v.y0 = static_cast<double*>(ref_[1].p), v.z0 = static_cast<double*>(ref_[2].p);
  }

 private:
  DeviceBytes key_, index_, sorted_key_, order_, count_, row_begin_, partner_, first_, last_, scratch_, temp_;
  DeviceBytes id_[2], ref_[3];
  int next_id_ = 0;
};

// After a rebuild: the slots' ids and the list's positions to the host.
template <class View>
void download_model_order(const View& v, std::uint32_t* id, double* x0, double* y0, double* z0, cudaStream_t stream) {
  check(cudaMemcpyAsync(id, v.id, v.n * sizeof(std::uint32_t), cudaMemcpyDeviceToHost, stream), "ids");
  check(cudaMemcpyAsync(x0, v.x0, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream), "list positions");
  check(cudaMemcpyAsync(y0, v.y0, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream), "list positions");
  check(cudaMemcpyAsync(z0, v.z0, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream), "list positions");
  check(cudaStreamSynchronize(stream), "order");
}

}  // namespace
}  // namespace cascade::gpu::cuda
