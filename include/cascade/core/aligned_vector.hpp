#pragma once
/// \file A std::vector whose storage starts on a 64-byte boundary (one cache line, one AVX-512
/// register), so that SIMD loops over structure-of-arrays data need no peel loop.

#include <cstddef>
#include <new>
#include <vector>

namespace cascade {

inline constexpr std::size_t kCacheLine = 64;
/// Arrays of at least this many bytes start on a 2 MiB boundary and are offered to the kernel
/// as transparent huge pages (advise_huge_pages): at 10^7 spheres every per-particle array is
/// 80 MB, and with 4 KiB pages the streams of a step cross a page (and the prefetchers stop)
/// every 64 lines.
inline constexpr std::size_t kHugeArrayBytes = std::size_t{4} << 20;
inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;

/// madvise(MADV_HUGEPAGE) on [p, p + bytes) where the system has it (Linux); nothing elsewhere.
/// The pages stay ordinary where the kernel has none to give.
void advise_huge_pages(void* p, std::size_t bytes) noexcept;

/// Allocator returning storage aligned to `Alignment` bytes.
template <class T, std::size_t Alignment = kCacheLine>
struct AlignedAllocator {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = AlignedAllocator<U, Alignment>;
  };

  AlignedAllocator() noexcept = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U, Alignment>&) noexcept {}

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    void* p = ::operator new(bytes, std::align_val_t{alignment_for(bytes)});
    if (bytes >= kHugeArrayBytes) advise_huge_pages(p, bytes);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept { ::operator delete(p, std::align_val_t{alignment_for(n * sizeof(T))}); }
  static constexpr std::size_t alignment_for(std::size_t bytes) {
    return bytes >= kHugeArrayBytes && kHugePageBytes > Alignment ? kHugePageBytes : Alignment;
  }

  template <class U>
  bool operator==(const AlignedAllocator<U, Alignment>&) const noexcept {
    return true;
  }
};

/// Contiguous, 64-byte aligned storage for one structure-of-arrays field.
template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

/// Grows `v` to at least `n` elements without ever shrinking its capacity; the contents are
/// unspecified afterwards. Used by every buffer that must not allocate once warmed up.
template <class V>
void resize_for_overwrite(V& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// Resizes `v` to `n` elements, growing the capacity by a quarter more than needed when it
/// must grow, so that sizes that creep upwards (contact lists in a compacting pile) reallocate
/// rarely instead of at every rebuild.
template <class V>
void resize_with_slack(V& v, std::size_t n) {
  if (n > v.capacity()) v.reserve(v.capacity() == 0 ? n : n + n / 4);  // slack only on regrowth
  v.resize(n);
}

}  // namespace cascade
