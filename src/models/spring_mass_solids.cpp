// Solids among spring-mass particles (the spheres of a World): each particle that touches one
// is pushed by the particles' own contact law, the solid by the opposite force (docs/world.md).

#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/models/spring_mass.hpp"

namespace cascade::models {

void SpringMassSystem::set_solids(std::span<const Solid> solids) {
  check_solids(solids, "among the particles");
  solids_.assign(solids.begin(), solids.end());
  solid_force_.assign(solids_.size(), Vec3{0, 0, 0});
  solid_torque_.assign(solids_.size(), Vec3{0, 0, 0});
}

void SpringMassSystem::collide_solids() {
  // Per solid, the particles of the grid's last build within R + r + skin of its centre (they
  // have moved less than skin / 2 since), then the distance now; solid by solid, in the grid's
  // order: the same sums on any thread count.
  const double r = s_.radius, k = s_.spring, c = s_.damping, kt = s_.shear, inv_m = 1.0 / mass_;
  const double skin = neighbors_.skin();
  const double* period = neighbors_.period();
  for (std::size_t s = 0; s < solids_.size(); ++s) {
    const Solid& b = solids_[s];
    const double reach = b.radius + r;
    Vec3 force{0, 0, 0}, torque{0, 0, 0};
    neighbors_.grid().for_each_in_box(b.centre[0], b.centre[1], b.centre[2], reach + skin, [&](const PairGeometry& g) {
      const std::uint32_t i = g.j;
      Vec3 d{b.centre[0] - p_.x[i], b.centre[1] - p_.y[i], b.centre[2] - p_.z[i]};  // particle → centre
      for (int a = 0; a < 3; ++a)
        if (period[a] > 0) d[a] -= period[a] * std::nearbyint(d[a] / period[a]);
      const double dist = std::sqrt(dot(d, d));
      if (!(dist < reach) || !(dist > 0)) return;
      const Vec3 u{d[0] / dist, d[1] / dist, d[2] / dist};
      const Vec3 arm{-b.radius * u[0], -b.radius * u[1], -b.radius * u[2]};  // centre → contact
      const Vec3 w = cross(b.spin, arm);
      const Vec3 dv{b.velocity[0] + w[0] - p_.vx[i], b.velocity[1] + w[1] - p_.vy[i], b.velocity[2] + w[2] - p_.vz[i]};
      const double vn = dot(dv, u);
      Vec3 f;  // on the particle, as collideSpheres with the ball as partner j (no attraction)
      for (int a = 0; a < 3; ++a) f[a] = -k * (reach - dist) * u[a] + c * dv[a] + kt * (dv[a] - vn * u[a]);
      p_.ax[i] += f[0] * inv_m, p_.ay[i] += f[1] * inv_m, p_.az[i] += f[2] * inv_m;
      const Vec3 on_ball{-f[0], -f[1], -f[2]};
      const Vec3 t = cross(arm, on_ball);
      for (int a = 0; a < 3; ++a) force[a] += on_ball[a], torque[a] += t[a];
    });
    solid_force_[s] = force, solid_torque_[s] = torque;
  }
}

}  // namespace cascade::models
