// SPH's evaluation: the lists when due, then the loops over partners for the active SIMD target
// (sph_kernels.inl, compiled here once per target).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "cascade/core/parallel.hpp"
#include "cascade/core/simd_targets.hpp"
#include "cascade/models/sph.hpp"
#include "cascade/models/sph_bodies.hpp"
#include "sph_detail.hpp"

#define CASCADE_SIMD_KERNELS "sph_kernels.inl"
#include "cascade/core/simd_foreach_target.inl"

namespace cascade::models {

void SphSystem::evaluate() {
  pressure_.resize(p_.size());  // IISPH starts from the last pressures: sorted with the particles
  if (neighbors_.update(p_, {&pressure_})) list_boundary(p_.x.data(), p_.y.data(), p_.z.data());
  if (!solids_.empty()) list_solids();
  simd::with_active_target([&](auto target) { forces<decltype(target)::value>(); });
}

}  // namespace cascade::models
