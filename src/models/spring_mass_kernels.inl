// The spring-mass particles' contacts with each other (collideSpheres) for one SIMD target:
// included by spring_mass.cpp once per target (core/simd_foreach_target.inl), every function
// compiled for that target. Eight particles side by side on every target (simd::Vec8: one
// AVX-512 register, two AVX2 ones), so that the lane groups are laid out alike. No guard.

namespace cascade {
namespace CASCADE_SIMD_NS {
namespace simd {
#include "cascade/core/simd_lanes.inl"
}  // namespace simd
#include "cascade/models/spring_mass_law.inl"
}  // namespace CASCADE_SIMD_NS

namespace models {

template <>
void SpringMassSystem::contacts<CASCADE_SIMD_TARGET>() {
  namespace simd = ::cascade::CASCADE_SIMD_NS::simd;
  namespace law = ::cascade::CASCADE_SIMD_NS::spring_mass;
  using Vec = simd::Vec8;
  constexpr std::size_t L = kGroup;
  static_assert(Vec::kLanes == L);
  const std::size_t n = p_.size();
  const double inv_m = 1.0 / mass_;
  const law::PairLaw pair{s_.spring, s_.damping, s_.shear, s_.attraction, 2.0 * s_.radius};
  const double* x = p_.x.data(), *y = p_.y.data(), *z = p_.z.data();
  const double* vx = p_.vx.data(), *vy = p_.vy.data(), *vz = p_.vz.data();
  double* ax = p_.ax.data(), *ay = p_.ay.data(), *az = p_.az.data();
  const double* period = neighbors_.period();
  const double inv_period[3] = {period[0] > 0 ? 1.0 / period[0] : 0.0, period[1] > 0 ? 1.0 / period[1] : 0.0,
                                period[2] > 0 ? 1.0 / period[2] : 0.0};
  const bool periodic = period[0] > 0 || period[1] > 0 || period[2] > 0;
  // Contacts (collideSpheres, spring_mass_law.inl), kGroup particles at a time, one in each lane,
  // walking their lists side by side (lane_list): independent chains keep the core busy where
  // one particle's handful of partners would leave it waiting on gathers and divisions. A
  // particle's padding entries name itself (r² = 0: masked out). Every pair is seen from both
  // sides, so each particle's sum stays with its worker and does not depend on the thread count;
  // each lane sums its row in order, as spring_mass_contacts does.
  const std::size_t groups = (n + L - 1) / L;
  const std::uint32_t* lanes = lane_index_.data();
  const std::uint32_t* gbegin = group_begin_.data();
  const auto all = simd::first_lanes<Vec>(L);
  parallel_for(groups, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t grp = b; grp < e; ++grp) {
      const std::uint32_t* self = lane_self_.data() + grp * L;
      const Vec xi = simd::gather(x, self, all), yi = simd::gather(y, self, all), zi = simd::gather(z, self, all);
      const Vec vxi = simd::gather(vx, self, all), vyi = simd::gather(vy, self, all), vzi = simd::gather(vz, self, all);
      Vec sx(0.0), sy(0.0), sz(0.0);
      for (std::uint32_t q = gbegin[grp]; q < gbegin[grp + 1]; ++q) {
        const std::uint32_t* j = lanes + std::size_t(q) * L;
        Vec dx = simd::gather(x, j, all) - xi, dy = simd::gather(y, j, all) - yi, dz = simd::gather(z, j, all) - zi;
        if (periodic) law::minimum_image(dx, dy, dz, period, inv_period);
        const law::Gap<Vec> g = law::gap(dx, dy, dz, pair);
        if (!simd::any(g.touching)) continue;
        const law::Push<Vec> f = law::collide_spheres(dx, dy, dz, g, simd::gather(vx, j, all) - vxi,
                                                      simd::gather(vy, j, all) - vyi, simd::gather(vz, j, all) - vzi, pair);
        sx = sx + f.x, sy = sy + f.y, sz = sz + f.z;
      }
      alignas(64) double fx[L], fy[L], fz[L];
      sx.store(fx), sy.store(fy), sz.store(fz);
      for (std::size_t l = 0; l < L && grp * L + l < n; ++l) {
        const std::size_t i = grp * L + l;
        ax[i] += fx[l] * inv_m, ay[i] += fy[l] * inv_m, az[i] += fz[l] * inv_m;
      }
    }
  }, 64);
}

}  // namespace models
}  // namespace cascade
