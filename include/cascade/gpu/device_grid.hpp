#pragma once
/// \file The uniform grid built on a CUDA device (src/gpu/cuda/device_grid.cu; only in builds with
/// CASCADE_CUDA): keys, CUB's stable radix sort, first/last, and every slot's partners in a
/// compressed list — grid/grid_bodies.hpp's bodies, one thread per element, so the slots and
/// pairs are exactly UniformGrid's. Device buffers grow to the largest size seen and are then
/// reused: a rebuild allocates nothing. C++17: nvcc compiles this header too.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "cascade/grid/grid_bodies.hpp"

namespace cascade::gpu {

class DeviceGrid {
 public:
  DeviceGrid();
  ~DeviceGrid();
  DeviceGrid(const DeviceGrid&) = delete;
  DeviceGrid& operator=(const DeviceGrid&) = delete;

  /// Copies the positions to the device and builds the grid of `layout` (UniformGrid::layout())
  /// and the partner list for `cutoff`. Throws cascade::Error on a CUDA error (named).
  void build(const double* x, const double* y, const double* z, std::size_t n, const GridLayout& layout, double cutoff);
  /// The build on positions already on the device (the last build's, moved by a kernel): what a
  /// GPU time step calls. The seconds of the device's work, by CUDA events.
  double rebuild_on_device(const GridLayout& layout, double cutoff);
  [[nodiscard]] std::size_t size() const;
  [[nodiscard]] std::size_t pair_count() const;
  /// The slots' input indices, the partner offsets (size() + 1) and the partners (slots), copied back.
  void download(std::vector<std::uint32_t>& order, std::vector<std::uint32_t>& offset,
                std::vector<std::uint32_t>& partner) const;

 private:
  struct Buffers;
  std::unique_ptr<Buffers> b_;
};

}  // namespace cascade::gpu
