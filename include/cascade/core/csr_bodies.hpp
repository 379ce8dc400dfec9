#pragma once
/// \file Per-element bodies (CASCADE_HD) for rows in compressed form (CSR: row i's entries at
/// [begin[i], begin[i + 1])), which the step backends' rebuilds share: each entry's row, where a
/// column starts in the sorted columns of a transpose, and a row sorted by a key. A transpose is
/// then: entry_rows, a stable sort of (column, row) pairs by column (CUB's radix sort on a device),
/// column_start for every column. C++17: nvcc compiles it.

#include <cstddef>
#include <cstdint>

#include "cascade/core/hd.hpp"

namespace cascade {

/// Row i's entries' row: row_of_entry[k] = i.
CASCADE_HD inline void entry_rows(std::size_t i, const std::uint32_t* begin, std::uint32_t* row_of_entry) {
  for (std::uint32_t k = begin[i]; k < begin[i + 1]; ++k) row_of_entry[k] = static_cast<std::uint32_t>(i);
}

/// The first of the `entries` sorted columns that is >= q: where column q's row starts.
CASCADE_HD inline std::uint32_t column_start(std::uint32_t q, const std::uint32_t* sorted_column, std::uint32_t entries) {
  std::uint32_t lo = 0, hi = entries;
  while (lo < hi) {
    const std::uint32_t mid = lo + (hi - lo) / 2;
    if (sorted_column[mid] < q) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

/// Row i's entries sorted by key(entry), ascending (insertion: rows are short; keys distinct).
template <class Key>
CASCADE_HD inline void sort_row(std::size_t i, const std::uint32_t* begin, std::uint32_t* index, Key&& key) {
  for (std::uint32_t k = begin[i] + 1; k < begin[i + 1]; ++k) {
    const std::uint32_t e = index[k];
    const auto ke = key(e);
    std::uint32_t m = k;
    for (; m > begin[i] && key(index[m - 1]) > ke; --m) index[m] = index[m - 1];
    index[m] = e;
  }
}

}  // namespace cascade
