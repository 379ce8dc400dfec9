#include "cascade/grid/multilevel_grid.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cascade/core/error.hpp"

namespace cascade {

void MultilevelGrid::build(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                           std::span<const double> reach, const MultilevelSpec& spec) {
  const std::size_t n = x.size();
  if (y.size() != n || z.size() != n || reach.size() != n)
    throw Error("multilevel grid: x, y, z and reach must hold the same number of particles");
  if (!(spec.ratio > 1.0) || !std::isfinite(spec.ratio)) throw Error("multilevel grid: the level ratio must be > 1");
  if (spec.max_levels < 1) throw Error("multilevel grid: at least one level");
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(reach[i] >= 0.0) || !std::isfinite(reach[i]))
      throw Error("multilevel grid: particle " + std::to_string(i) + " has an invalid reach " + std::to_string(reach[i]));
    lo = std::min(lo, reach[i]);
    hi = std::max(hi, reach[i]);
  }
  if (n == 0 || hi == 0.0) lo = hi = 1.0;  // all coincident-point queries: any cell size works

  // Levels: the finest cell is the smallest reach, each coarser one `ratio` times larger, and the
  // top one the largest reach (at most max_levels). Level of a particle: the finest whose cell
  // holds its reach. Anchored at the bottom, the finest level — where most particles of a
  // polydisperse packing live — has the tightest cell: anchored at the top, its cell was up to
  // `ratio` times the small reach (1.56x at size ratio 50: 3.8x the candidates).
  lo = std::max(lo, 1e-300);
  int count = 1;
  while (count < spec.max_levels && lo * std::pow(spec.ratio, count - 1) < hi) ++count;
  levels_.resize(static_cast<std::size_t>(count));
  for (int l = 0; l < count; ++l) {
    Level& lv = levels_[static_cast<std::size_t>(l)];
    lv.cell = l == count - 1 ? hi : lo * std::pow(spec.ratio, l);
    lv.ids.clear();
    lv.x.clear(), lv.y.clear(), lv.z.clear(), lv.reach.clear();
  }
  for (std::size_t i = 0; i < n; ++i) {
    int l = 0;
    while (l < count - 1 && levels_[static_cast<std::size_t>(l)].cell < reach[i]) ++l;
    Level& lv = levels_[static_cast<std::size_t>(l)];
    lv.ids.push_back(static_cast<std::uint32_t>(i));
    lv.x.push_back(x[i]), lv.y.push_back(y[i]), lv.z.push_back(z[i]);
  }
  for (Level& lv : levels_) {
    GridSpec g;
    g.cell_size = lv.cell > 0.0 ? lv.cell : 1.0;
    g.domain = spec.domain;
    g.periodic = spec.periodic;
    if (spec.domain)
      for (int a = 0; a < 3; ++a)
        if (spec.periodic[a]) g.cell_size = std::min(g.cell_size, 0.5 * (spec.domain->max[a] - spec.domain->min[a]));
    lv.grid.build(lv.x, lv.y, lv.z, g);
    const std::span<const std::uint32_t> order = lv.grid.sorted_order();
    lv.reach.resize(lv.ids.size());
    for (std::size_t s = 0; s < order.size(); ++s) lv.reach[s] = reach[lv.ids[order[s]]];
  }
}

std::size_t MultilevelGrid::memory_bytes() const {
  std::size_t bytes = 0;
  for (const Level& lv : levels_)
    bytes += lv.grid.memory_bytes() + lv.ids.capacity() * sizeof(std::uint32_t) +
             (lv.x.capacity() + lv.y.capacity() + lv.z.capacity() + lv.reach.capacity()) * sizeof(double);
  return bytes;
}

}  // namespace cascade
