#pragma once
/// \file A std::vector whose storage starts on a 64-byte boundary (one cache line, one AVX-512
/// register), so that SIMD loops over structure-of-arrays data need no peel loop.

#include <cstddef>
#include <new>
#include <vector>

namespace cascade {

inline constexpr std::size_t kCacheLine = 64;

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
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t{Alignment}));
  }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t{Alignment}); }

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
