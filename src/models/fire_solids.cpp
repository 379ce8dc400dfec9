// Solids in the fire (the spheres of a World): fire particles are kept out of them, as smoke
// flows round a stone; the solids feel nothing (docs/world.md).

#include <algorithm>
#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/models/fire.hpp"

namespace cascade::models {

void FireSystem::set_solids(std::span<const Solid> solids) {
  check_solids(solids, "in the fire");
  solids_.assign(solids.begin(), solids.end());
  solid_zero_.assign(solids_.size(), Vec3{0, 0, 0});
}

void FireSystem::keep_out_of_solids() {
  // The solids' centres in a grid whose cells are at least the largest radius, so that the
  // 27 cells around a particle hold every solid it can be in; each particle on its own (the
  // same result on any thread count).
  double largest = 0;
  for (int a = 0; a < 3; ++a) solid_x_[a].resize(solids_.size());
  for (std::size_t k = 0; k < solids_.size(); ++k) {
    largest = std::max(largest, solids_[k].radius);
    for (int a = 0; a < 3; ++a) solid_x_[a][k] = solids_[k].centre[a];
  }
  GridSpec spec;
  spec.cell_size = largest;
  solids_grid_.build(solid_x_[0], solid_x_[1], solid_x_[2], spec);
  parallel_for(p_.size(), [&](std::size_t first, std::size_t end, int) {
    for (std::size_t i = first; i < end; ++i) {
      solids_grid_.for_each_near(p_.x[i], p_.y[i], p_.z[i], largest, [&](const PairGeometry& g) {
        const Solid& b = solids_[solids_grid_.original_index(g.j)];
        // g: from the particle to the centre as the grid saw it; the distance now.
        const Vec3 d{p_.x[i] - b.centre[0], p_.y[i] - b.centre[1], p_.z[i] - b.centre[2]};
        const double dist = std::sqrt(dot(d, d));
        if (!(dist < b.radius) || !(dist > 0)) return;
        const Vec3 u{d[0] / dist, d[1] / dist, d[2] / dist};
        p_.x[i] = b.centre[0] + b.radius * u[0], p_.y[i] = b.centre[1] + b.radius * u[1], p_.z[i] = b.centre[2] + b.radius * u[2];
        const Vec3 w = cross(b.spin, Vec3{b.radius * u[0], b.radius * u[1], b.radius * u[2]});
        const Vec3 rel{p_.vx[i] - b.velocity[0] - w[0], p_.vy[i] - b.velocity[1] - w[1], p_.vz[i] - b.velocity[2] - w[2]};
        const double into = dot(rel, u);
        if (into < 0) p_.vx[i] -= into * u[0], p_.vy[i] -= into * u[1], p_.vz[i] -= into * u[2];
      });
    }
  }, 2048);
}

}  // namespace cascade::models
