#include "cascade/core/aligned_vector.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace cascade {

void advise_huge_pages(void* p, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Whole huge pages inside the block only (the block starts on one: AlignedAllocator).
  const std::size_t whole = bytes / kHugePageBytes * kHugePageBytes;
  if (whole > 0) (void)madvise(p, whole, MADV_HUGEPAGE);  // a hint: failure leaves small pages
#else
  (void)p, (void)bytes;
#endif
}

}  // namespace cascade
