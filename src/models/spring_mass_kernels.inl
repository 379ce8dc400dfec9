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
  // each lane sums its row in order, as spring_mass_contacts does. Every lane is read (padding
  // included): plain loads, not the gather instruction (+15 % on AVX2, +11 % on AVX-512, Zen 5, measured).
  const std::size_t groups = (n + L - 1) / L;
  const std::uint32_t* lanes = lane_index_.data();
  const std::uint32_t* gbegin = group_begin_.data();
  parallel_for(groups, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t grp = b; grp < e; ++grp) {
      const std::uint32_t* self = lane_self_.data() + grp * L;
      const Vec xi = simd::load_lanes<Vec>(x, self), yi = simd::load_lanes<Vec>(y, self), zi = simd::load_lanes<Vec>(z, self);
      const Vec vxi = simd::load_lanes<Vec>(vx, self), vyi = simd::load_lanes<Vec>(vy, self), vzi = simd::load_lanes<Vec>(vz, self);
      Vec sx(0.0), sy(0.0), sz(0.0);
      for (std::uint32_t q = gbegin[grp]; q < gbegin[grp + 1]; ++q) {
        const std::uint32_t* j = lanes + std::size_t(q) * L;
        Vec dx = simd::load_lanes<Vec>(x, j) - xi, dy = simd::load_lanes<Vec>(y, j) - yi, dz = simd::load_lanes<Vec>(z, j) - zi;
        if (periodic) law::minimum_image(dx, dy, dz, period, inv_period);
        const law::Gap<Vec> g = law::gap(dx, dy, dz, pair);
        if (!simd::any(g.touching)) continue;
        const law::Push<Vec> f = law::collide_spheres(dx, dy, dz, g, simd::load_lanes<Vec>(vx, j) - vxi,
                                                      simd::load_lanes<Vec>(vy, j) - vyi, simd::load_lanes<Vec>(vz, j) - vzi, pair);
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
