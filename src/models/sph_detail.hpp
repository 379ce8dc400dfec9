#pragma once
// Internal to the SPH model (sph.cpp, sph_solids.cpp, sph_kernels.inl): the partner rows that
// walls and moving solids share, and where boundary pressures go.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/math.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/grid/verlet_list.hpp"

namespace cascade::models::sph_detail {

// Rows of partners in compressed form (begin: rows + 1 offsets; index padded for the SIMD
// gathers): each(i, add) calls add(j) for each partner j of row i, in the order it is to be
// kept; it runs twice per row (counts, then entries), rows in parallel.
template <class Each>
void build_rows(std::size_t rows, AlignedVector<std::uint32_t>& begin, AlignedVector<std::uint32_t>& index,
                std::size_t grain, Each&& each) {
  resize_with_slack(begin, rows + 1);
  begin[0] = 0;
  parallel_for(rows, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      std::uint32_t c = 0;
      each(i, [&](std::uint32_t) { ++c; });
      begin[i + 1] = c;
    }
  }, grain);
  for (std::size_t i = 0; i < rows; ++i) begin[i + 1] += begin[i];
  resize_with_slack(index, begin[rows] + VerletList::kPadding);
  parallel_for(rows, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      std::uint32_t at = begin[i];
      each(i, [&](std::uint32_t j) { index[at++] = j; });
    }
  }, grain);
}

// The transpose of `rows` rows (begin, index) over `columns`: row j of the result lists the i
// whose rows name j, in increasing i.
inline void transpose_rows(std::size_t rows, std::size_t columns, const std::uint32_t* begin, const std::uint32_t* index,
                           AlignedVector<std::uint32_t>& out_begin, AlignedVector<std::uint32_t>& out_index,
                           AlignedVector<std::uint32_t>& cursor) {
  resize_with_slack(out_begin, columns + 1);
  std::fill(out_begin.begin(), out_begin.begin() + static_cast<std::ptrdiff_t>(columns + 1), 0u);
  for (std::uint32_t k = 0; k < begin[rows]; ++k) ++out_begin[index[k] + 1];
  for (std::size_t j = 0; j < columns; ++j) out_begin[j + 1] += out_begin[j];
  resize_with_slack(out_index, out_begin[columns] + VerletList::kPadding);
  resize_with_slack(cursor, columns);
  std::copy(out_begin.begin(), out_begin.begin() + static_cast<std::ptrdiff_t>(columns), cursor.begin());
  for (std::uint32_t i = 0; i < rows; ++i)
    for (std::uint32_t k = begin[i]; k < begin[i + 1]; ++k) out_index[cursor[index[k]]++] = i;
}

// Boundary particles (fixed walls or moving solids) and their fluid partners (CSR by boundary
// particle), and where their pressures go.
struct BoundaryPressures {
  const double *bx, *by, *bz;
  const double *ax = nullptr, *ay = nullptr, *az = nullptr;  // per particle; nullptr: at rest
  const std::uint32_t *begin, *index;
  double *pressure, *rho, *p_over_rho2;
  std::size_t count;
};

}  // namespace cascade::models::sph_detail
