// What the step backends' .cu files share: the CUDA error check, device bytes that grow and are
// reused, the launch shape, and the mirror of a view (a plain struct of pointers): its arrays
// copied to device buffers and back through the view's for_each_array, the device pointers
// written into the device's copy of the view. Header of src/gpu/cuda only.
#pragma once

#include <cub/block/block_reduce.cuh>
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "cascade/core/error.hpp"

namespace cascade::gpu::cuda {

inline void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw Error(std::string("CUDA: ") + what + ": " + cudaGetErrorString(e));
}

// Device bytes that grow to the largest size asked and are then reused: no allocation per step.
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
  DeviceBytes& operator=(DeviceBytes&& o) noexcept {
    if (this != &o) {
      if (p) cudaFree(p);
      p = o.p, capacity = o.capacity;
      o.p = nullptr, o.capacity = 0;
    }
    return *this;
  }
  ~DeviceBytes() {
    if (p) cudaFree(p);
  }
};

inline constexpr unsigned kBlock = 256;
inline unsigned blocks_for(std::size_t n) { return static_cast<unsigned>((n + kBlock - 1) / kBlock); }

template <class F>
__global__ void each_index_kernel(std::uint32_t n, F f) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) f(i);
}

// f(i) for every i < n, one thread each (f: a __device__ lambda taking its arrays by value).
template <class F>
void launch(std::uint32_t n, cudaStream_t stream, const char* what, F f) {
  if (n > 0) each_index_kernel<<<blocks_for(n), kBlock, 0, stream>>>(n, f);
  check(cudaGetLastError(), what);
}

// The exclusive scan of count[0, n] (count[n] = 0) into begin[0, n]; begin[n] (the total) read back.
inline std::uint32_t exclusive_scan(std::uint32_t* count, std::uint32_t* begin, std::uint32_t n, DeviceBytes& temp,
                                    cudaStream_t stream);

// A double's bits as an unsigned number that orders as the doubles do (−0 below +0), and back.
__device__ inline unsigned long long ordered_bits(double x) {
  const auto b = static_cast<unsigned long long>(__double_as_longlong(x));
  return (b >> 63) ? ~b : b | 0x8000000000000000ull;
}
inline double from_ordered_bits(unsigned long long k) {
  const unsigned long long b = (k >> 63) ? k & 0x7fffffffffffffffull : ~k;
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

// The bounding box of the finite coordinates of n points (bounding_box of uniform_grid.hpp: 0
// and 1 on an axis with none), by atomics on the ordered bits; `scratch`: 6 numbers on the device.
inline void device_bounds(const double* x, const double* y, const double* z, std::uint32_t n, unsigned long long* scratch,
                          cudaStream_t stream, double lo[3], double hi[3]) {
  unsigned long long start[6];
  for (int a = 0; a < 3; ++a) start[a] = ~0ull, start[3 + a] = 0ull;
  check(cudaMemcpyAsync(scratch, start, sizeof start, cudaMemcpyHostToDevice, stream), "bounds");
  launch(n, stream, "bounds", [=] __device__(std::uint32_t i) {
    const double c[3] = {x[i], y[i], z[i]};
    for (int a = 0; a < 3; ++a)
      if (fabs(c[a]) <= 1.7976931348623157e308) atomicMin(&scratch[a], ordered_bits(c[a])), atomicMax(&scratch[3 + a], ordered_bits(c[a]));
  });
  unsigned long long got[6];
  check(cudaMemcpyAsync(got, scratch, sizeof got, cudaMemcpyDeviceToHost, stream), "bounds");
  check(cudaStreamSynchronize(stream), "bounds");
  for (int a = 0; a < 3; ++a) {
    const bool any = got[a] != ~0ull;
    lo[a] = any ? from_ordered_bits(got[a]) : 0.0, hi[a] = any ? from_ordered_bits(got[3 + a]) : 1.0;
  }
}

// The larger of two (cub::Max is gone from CUB 3).
struct Larger {
  __device__ unsigned long long operator()(unsigned long long a, unsigned long long b) const { return a > b ? a : b; }
};

// A kick pass's reductions on the device: the first slot of two kinds (blown up, left the
// domain; n: none) and the largest squared move since the list was built, as the bits of a
// non-negative double (which order as the values do); NaN moves are left out, as std::max leaves
// them on the CPU. Every thread of a block calls reduce_kick (those past n with nothing found).
struct KickReduced {
  unsigned long long first[2], move2_bits;
};

__device__ inline void reduce_kick(KickReduced* out, std::uint32_t i, bool first0, bool first1, double move2) {
  using Reduce = cub::BlockReduce<unsigned long long, kBlock>;
  __shared__ typename Reduce::TempStorage temp;
  if (first0) atomicMin(&out->first[0], static_cast<unsigned long long>(i));
  if (first1) atomicMin(&out->first[1], static_cast<unsigned long long>(i));
  const unsigned long long bits = move2 == move2 ? static_cast<unsigned long long>(__double_as_longlong(move2)) : 0ull;
  const unsigned long long block_max = Reduce(temp).Reduce(bits, Larger{});
  if (threadIdx.x == 0) atomicMax(&out->move2_bits, block_max);
}

// The host's side of it: reset before the kick's launch, read after (waits for the stream).
class KickReduction {
 public:
  KickReduction() { check(cudaMalloc(&d_, sizeof(KickReduced)), "allocate"); }
  ~KickReduction() { cudaFree(d_); }
  KickReduction(const KickReduction&) = delete;
  KickReduction& operator=(const KickReduction&) = delete;
  KickReduced* reset(std::size_t n, cudaStream_t stream) {
    start_ = {{n, n}, 0};
    check(cudaMemcpyAsync(d_, &start_, sizeof start_, cudaMemcpyHostToDevice, stream), "kick");
    return d_;
  }
  // The first slots and the largest move.
  void read(cudaStream_t stream, std::size_t& first0, std::size_t& first1, double& move2) {
    KickReduced r{};
    check(cudaMemcpyAsync(&r, d_, sizeof r, cudaMemcpyDeviceToHost, stream), "kick");
    check(cudaStreamSynchronize(stream), "kick");
    first0 = static_cast<std::size_t>(r.first[0]), first1 = static_cast<std::size_t>(r.first[1]);
    std::memcpy(&move2, &r.move2_bits, sizeof move2);
  }

 private:
  KickReduced* d_ = nullptr;
  KickReduced start_{};  // (pinned by being a member while the copy is in flight)
};

// A view's arrays on the device: upload() copies every array for_each_array lists into a buffer
// of its own and points the device view at them; download() copies back those the steps change.
template <class View>
class Mirror {
 public:
  View dev{};

  template <class ForEach>
  void upload(const View& host, ForEach for_each, cudaStream_t stream) {
    dev = host;
    std::size_t q = 0;
    for_each(host, dev, [&](auto* from, auto*& to, std::size_t count, bool) {
      using T = std::remove_cv_t<std::remove_pointer_t<decltype(from)>>;
      if (q == buffers_.size()) buffers_.emplace_back();
      DeviceBytes& b = buffers_[q++];
      b.reserve(count * sizeof(T));
      if (count > 0) check(cudaMemcpyAsync(b.p, from, count * sizeof(T), cudaMemcpyHostToDevice, stream), "upload");
      to = static_cast<T*>(b.p);
    });
    check(cudaStreamSynchronize(stream), "upload");  // the host's arrays may change after this
  }

  template <class ForEach>
  void download(const View& host, ForEach for_each, cudaStream_t stream) {
    for_each(host, dev, [&](auto* to, auto* from, std::size_t count, bool changes) {
      using T = std::remove_pointer_t<decltype(to)>;
      if constexpr (!std::is_const_v<T>)
        if (changes && count > 0) check(cudaMemcpyAsync(to, from, count * sizeof(T), cudaMemcpyDeviceToHost, stream), "download");
    });
    check(cudaStreamSynchronize(stream), "download");
  }

 private:
  std::vector<DeviceBytes> buffers_;
};

// CUB's stable radix sort of n (key, value) pairs, the keys below `range` (the bits it needs).
inline void radix_sort_pairs(const std::uint32_t* key, std::uint32_t* sorted_key, const std::uint32_t* value,
                             std::uint32_t* sorted_value, std::uint32_t n, std::size_t range, DeviceBytes& temp,
                             cudaStream_t stream) {
  int bits = 1;
  while (bits < 32 && (std::size_t{1} << bits) < range) ++bits;
  std::size_t bytes = 0;
  check(cub::DeviceRadixSort::SortPairs(nullptr, bytes, key, sorted_key, value, sorted_value, n, 0, bits, stream), "sort size");
  temp.reserve(bytes);
  bytes = temp.capacity;
  check(cub::DeviceRadixSort::SortPairs(temp.p, bytes, key, sorted_key, value, sorted_value, n, 0, bits, stream), "sort");
}

inline std::uint32_t exclusive_scan(std::uint32_t* count, std::uint32_t* begin, std::uint32_t n, DeviceBytes& temp,
                                    cudaStream_t stream) {
  std::size_t bytes = 0;
  check(cub::DeviceScan::ExclusiveSum(nullptr, bytes, count, begin, n + 1, stream), "scan size");
  temp.reserve(bytes);
  bytes = temp.capacity;
  check(cub::DeviceScan::ExclusiveSum(temp.p, bytes, count, begin, n + 1, stream), "scan");
  std::uint32_t total = 0;
  check(cudaMemcpyAsync(&total, begin + n, sizeof total, cudaMemcpyDeviceToHost, stream), "scan total");
  check(cudaStreamSynchronize(stream), "scan total");
  return total;
}

}  // namespace cascade::gpu::cuda
