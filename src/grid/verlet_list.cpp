#include "cascade/grid/verlet_list.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cascade/core/parallel.hpp"

namespace cascade {

void VerletList::build(const UniformGrid& grid, double reach) {
  list_.build_full(grid, reach);
  const std::size_t n = grid.size();
  resize_with_slack(x0_, n), resize_with_slack(y0_, n), resize_with_slack(z0_, n);
  std::memcpy(x0_.data(), grid.sorted_x(), n * sizeof(double));
  std::memcpy(y0_.data(), grid.sorted_y(), n * sizeof(double));
  std::memcpy(z0_.data(), grid.sorted_z(), n * sizeof(double));
}

bool VerletList::moved(const double* x, const double* y, const double* z, double half_skin, const double period[3]) const {
  const std::size_t n = size();
  const double limit2 = half_skin * half_skin;
  double worst = 0;
  const double* ref[3] = {x0_.data(), y0_.data(), z0_.data()};
  const double* now[3] = {x, y, z};
  const int workers = workers_for(n, 8192);
#pragma omp parallel for reduction(max : worst) num_threads(workers) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      double d = now[a][i] - ref[a][i];
      if (period[a] > 0) d -= period[a] * std::nearbyint(d / period[a]);
      d2 += d * d;
    }
    worst = std::max(worst, d2);
  }
  return !(worst <= limit2);  // NaN counts as moved
}

std::size_t VerletList::memory_bytes() const {
  return list_.memory_bytes() + (x0_.capacity() + y0_.capacity() + z0_.capacity()) * sizeof(double);
}

}  // namespace cascade
