// Solids in the vortex flow (the spheres of a World): each a dipole of potential flow that turns
// the flow round it, vortons and passive particles kept out of it (docs/world.md).

#include <algorithm>
#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/models/vortex.hpp"

namespace cascade::models {

void VortexSystem::set_solids(std::span<const Solid> solids) {
  check_solids(solids, "in the vortex flow");
  solids_.assign(solids.begin(), solids.end());
  solid_zero_.assign(solids_.size(), Vec3{0, 0, 0});
  dipole_.assign(solids_.size(), Vec3{0, 0, 0});
  if (passive_) passive_->set_solids(solids);
}

void VortexSystem::set_dipoles() {
  // U: the flow the sphere sits in (the vortons' velocity at its centre) relative to it.
  for (std::size_t k = 0; k < solids_.size(); ++k) {
    const Vec3 u = velocity_at(solids_[k].centre);
    for (int a = 0; a < 3; ++a) dipole_[k][a] = u[a] - solids_[k].velocity[a];
  }
}

Vec3 VortexSystem::solid_velocity_at(const Vec3& x) const {
  // Potential flow past a sphere: φ = U·r R³ / (2 r³) added to the uniform U, whose gradient
  // (R³ / 2 r³) (U − 3 (U·r̂) r̂) cancels U's normal part on the surface. Inside (r < R) the
  // surface's value at that direction.
  Vec3 out{0, 0, 0};
  for (std::size_t k = 0; k < solids_.size(); ++k) {
    const Solid& b = solids_[k];
    const Vec3 d{x[0] - b.centre[0], x[1] - b.centre[1], x[2] - b.centre[2]};
    const double r = std::sqrt(dot(d, d));
    if (!(r > 0)) continue;
    const Vec3 n{d[0] / r, d[1] / r, d[2] / r};
    const double rr = std::max(r, b.radius), f = 0.5 * b.radius * b.radius * b.radius / (rr * rr * rr);
    const double un = dot(dipole_[k], n);
    for (int a = 0; a < 3; ++a) out[a] += f * (dipole_[k][a] - 3.0 * un * n[a]);
  }
  return out;
}

void VortexSystem::add_solid_velocity(const Vortons& at, std::vector<Vec3>& u) const {
  parallel_for(at.size(), [&](std::size_t first, std::size_t end, int) {
    for (std::size_t i = first; i < end; ++i) {
      const Vec3 d = solid_velocity_at({at.p.x[i], at.p.y[i], at.p.z[i]});
      for (int a = 0; a < 3; ++a) u[i][a] += d[a];
    }
  }, 256);
}

void VortexSystem::keep_vortons_out() {
  for (std::size_t i = 0; i < v_.size(); ++i)
    for (const Solid& b : solids_) {
      const Vec3 d{v_.p.x[i] - b.centre[0], v_.p.y[i] - b.centre[1], v_.p.z[i] - b.centre[2]};
      const double r = std::sqrt(dot(d, d));
      if (!(r < b.radius) || !(r > 0)) continue;
      v_.p.x[i] = b.centre[0] + b.radius * d[0] / r, v_.p.y[i] = b.centre[1] + b.radius * d[1] / r,
      v_.p.z[i] = b.centre[2] + b.radius * d[2] / r;
    }
}

}  // namespace cascade::models
