#include "cascade/grid/neighbor_list.hpp"

namespace cascade {

void NeighborList::build_full(const UniformGrid& grid, double reach) {
  // Two scans of the grid (counts, then partners written in place): a rebuild runs every few
  // steps, and no per-worker copy of the list is needed.
  const std::size_t n = grid.size();
  clear_rows(n);
  std::uint32_t* count = begin_.data() + 1;
  grid.for_each_neighbor_batch(reach, [&](int, const NeighborBatch& b) { count[b.i] += b.count; });
  start_rows(n);
  cursor_.assign(static_cast<std::size_t>(thread_count()), Cursor{});
  grid.for_each_neighbor_batch(reach, [&](int w, const NeighborBatch& b) {
    Cursor& c = cursor_[static_cast<std::size_t>(w)];
    if (c.i != b.i) c.i = b.i, c.at = begin_[b.i];  // a particle's batches come one after another
    std::memcpy(index_.data() + c.at, b.j, b.count * sizeof(std::uint32_t));
    c.at += b.count;
  });
}

}  // namespace cascade
