#include "cascade/grid/box_bins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/error.hpp"

namespace cascade {

namespace {

bool finite_box(double a, double b, double c, double d, double e, double f) {
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(d) && std::isfinite(e) &&
         std::isfinite(f);
}

}  // namespace

void BoxBins::build(std::span<const double> min_x, std::span<const double> min_y, std::span<const double> min_z,
                    std::span<const double> max_x, std::span<const double> max_y, std::span<const double> max_z,
                    double cell, std::size_t max_cells) {
  if (!(cell > 0) || !std::isfinite(cell)) throw Error("box bins: the cell edge must be a positive number");
  const std::size_t n = min_x.size();
  std::array<double, 3> lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::infinity()};
  std::array<double, 3> hi{-lo[0], -lo[1], -lo[2]};
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite_box(min_x[i], min_y[i], min_z[i], max_x[i], max_y[i], max_z[i])) continue;
    any = true;
    lo[0] = std::min(lo[0], min_x[i]), lo[1] = std::min(lo[1], min_y[i]), lo[2] = std::min(lo[2], min_z[i]);
    hi[0] = std::max(hi[0], max_x[i]), hi[1] = std::max(hi[1], max_y[i]), hi[2] = std::max(hi[2], max_z[i]);
  }
  if (!any) lo = hi = {0, 0, 0};
  // Cells of edge `cell`, enlarged until there are at most max_cells of them.
  double edge = cell;
  max_cells = std::max<std::size_t>(max_cells, 1);
  for (;;) {
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= std::floor((hi[a] - lo[a]) / edge) + 1;
    if (cells <= double(max_cells)) break;
    edge *= std::max(1.01, std::cbrt(cells / double(max_cells)));
  }
  edge_ = edge, inv_edge_ = 1.0 / edge;
  origin_ = lo;
  for (int a = 0; a < 3; ++a) dims_[a] = static_cast<std::uint32_t>(std::floor((hi[a] - lo[a]) * inv_edge_)) + 1;
  const std::size_t cells = std::size_t{dims_[0]} * dims_[1] * dims_[2];
  begin_.assign(cells + 1, 0);
  std::array<std::uint32_t, 3> a{}, b{};
  auto each_cell = [&](std::size_t i, auto&& f) {
    range(min_x[i], min_y[i], min_z[i], max_x[i], max_y[i], max_z[i], a, b);
    for (std::uint32_t z = a[2]; z <= b[2]; ++z)
      for (std::uint32_t y = a[1]; y <= b[1]; ++y)
        for (std::uint32_t x = a[0]; x <= b[0]; ++x) f(x + dims_[0] * (y + std::size_t{dims_[1]} * z));
  };
  std::size_t total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite_box(min_x[i], min_y[i], min_z[i], max_x[i], max_y[i], max_z[i])) continue;
    each_cell(i, [&](std::size_t c) { ++begin_[c + 1], ++total; });
  }
  if (total > std::numeric_limits<std::uint32_t>::max()) throw Error("box bins: more than 2^32 entries");
  for (std::size_t c = 0; c < cells; ++c) begin_[c + 1] += begin_[c];
  resize_with_slack(box_, total);
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite_box(min_x[i], min_y[i], min_z[i], max_x[i], max_y[i], max_z[i])) continue;
    each_cell(i, [&](std::size_t c) { box_[begin_[c]++] = static_cast<std::uint32_t>(i); });
  }
  for (std::size_t c = cells; c > 0; --c) begin_[c] = begin_[c - 1];
  begin_[0] = 0;
}

void BoxBins::range(double lo_x, double lo_y, double lo_z, double hi_x, double hi_y, double hi_z,
                    std::array<std::uint32_t, 3>& lo, std::array<std::uint32_t, 3>& hi) const {
  const double l[3] = {lo_x, lo_y, lo_z}, h[3] = {hi_x, hi_y, hi_z};
  for (int a = 0; a < 3; ++a) {
    const double top = double(dims_[a] - 1);
    lo[a] = static_cast<std::uint32_t>(std::clamp(std::floor((l[a] - origin_[a]) * inv_edge_), 0.0, top));
    hi[a] = static_cast<std::uint32_t>(std::clamp(std::floor((h[a] - origin_[a]) * inv_edge_), 0.0, top));
  }
}

std::span<const std::uint32_t> BoxBins::at(double x, double y, double z) const {
  if (begin_.empty()) return {};
  const double p[3] = {x, y, z};
  std::size_t index[3];
  for (int a = 0; a < 3; ++a) {
    const double c = std::floor((p[a] - origin_[a]) * inv_edge_);
    if (!(c >= 0.0 && c < double(dims_[a]))) return {};  // outside every box (or not a number)
    index[a] = static_cast<std::size_t>(c);
  }
  const std::size_t cell = index[0] + dims_[0] * (index[1] + std::size_t{dims_[1]} * index[2]);
  return {box_.data() + begin_[cell], begin_[cell + 1] - begin_[cell]};
}

}  // namespace cascade
