// The grid's launches that more than one .cu file makes (device_grid.cu, device_spring_mass.cu):
// one thread per element calling grid/grid_bodies.hpp's bodies. Header of src/gpu/cuda only.
#pragma once

#include <cstdint>

#include "cascade/grid/grid_bodies.hpp"

namespace cascade::gpu::cuda {
namespace {  // (each .cu its own copy of the launches)

// Step 1: every point's cell, and its index (the sort's values).
__global__ void keys_kernel(GridLayout g, const double* x, const double* y, const double* z, std::uint32_t n,
                                   std::uint32_t* key, std::uint32_t* index) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  key[i] = cell_key(g, x[i], y[i], z[i]);
  index[i] = i;
}

// Step 3: first/last of every occupied cell (first and last filled with kEmptyCell before).
__global__ void bounds_kernel(const std::uint32_t* sorted_key, std::uint32_t n, std::uint32_t* first,
                                     std::uint32_t* last) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s < n) mark_cell_bounds(s, sorted_key, n, first, last);
}

// Step 4a: every slot's partner count (kFull: full rows; else j > slot); count[n] = 0, so that
// an exclusive scan of n + 1 counts ends with the total.
template <bool kFull>
__global__ void count_kernel(GridView v, double cutoff2, std::uint32_t* count) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s < v.n) count[s] = count_partners<kFull>(v, s, cutoff2);
  if (s == v.n) count[s] = 0;
}

// Step 4b: every slot's partners at its offset.
template <bool kFull>
__global__ void write_kernel(GridView v, double cutoff2, const std::uint32_t* offset, std::uint32_t* partner) {
  const std::uint32_t s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s < v.n) write_partners<kFull>(v, s, cutoff2, offset[s], partner);
}

}  // namespace
}  // namespace cascade::gpu::cuda
