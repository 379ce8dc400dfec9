#pragma once
/// \file What the files of DemEngine (dem_system, dem_rebuild, dem_forces, dem_integrate,
/// dem_state .cpp) share: the neighbour-list entry's flag bit, the share store's constants and
/// the scalar contact law. Internal to src/dem.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/dem/contact_model.hpp"
#include "cascade/dem/dem_bodies.hpp"

namespace cascade::dem_detail {

// A material the sphere law can use: errors name it by index and name.
inline void check_material(const Material& m, std::size_t index) {
  const std::string who = "material " + std::to_string(index) + " ('" + m.name + "')";
  auto positive = [&](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw Error(who + ": " + what + " must be a positive number");
  };
  positive(m.density, "density");
  positive(m.youngs_modulus, "youngs_modulus");
  if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5))
    throw Error(who + ": poisson_ratio must lie in (-1, 0.5)");
  if (!(m.restitution > 0.0 && m.restitution <= 1.0))
    throw Error(who + ": restitution must lie in (0, 1]");
  if (!(m.friction >= 0.0) || !std::isfinite(m.friction))
    throw Error(who + ": friction must be a number >= 0");
  if (!(m.rolling_friction >= 0.0) || !std::isfinite(m.rolling_friction))
    throw Error(who + ": rolling_friction must be a number >= 0");
  if (!(m.cohesion_energy_density >= 0.0) || !std::isfinite(m.cohesion_energy_density))
    throw Error(who + ": cohesion_energy_density must be a number >= 0 [J/m^3]");
  if (!(m.surface_tension >= 0.0) || !std::isfinite(m.surface_tension) || !(m.liquid_volume >= 0.0) ||
      !std::isfinite(m.liquid_volume) || !(m.contact_angle >= 0.0 && m.contact_angle < 90.0))
    throw Error(who + ": surface_tension and liquid_volume must be numbers >= 0, contact_angle in [0, 90) degrees");
  if (!(m.work_of_adhesion >= 0.0) || !std::isfinite(m.work_of_adhesion))
    throw Error(who + ": work_of_adhesion must be a number >= 0 [J/m^2]");
}


inline std::string vec_text(double a, double b, double c) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g)", a, b, c);
  return buf;
}

// The top bit of a neighbour-list entry is set while its spring may be non-zero (clear: the
// spring is exactly zero). An entry that does not touch then costs the row scan its 4 bytes,
// not 4 + the spring's 24: at 6 entries per sphere that is most of the scan's memory traffic.
constexpr std::uint32_t kSpringSet = 0x80000000u;
constexpr std::uint32_t partner_of(std::uint32_t entry) { return entry & ~kSpringSet; }

constexpr std::size_t kShareBlock = 64;  // shares a worker takes from the store at a time
constexpr std::size_t kStoreCheck = 1000;  // steps between looks at the share store's size (give_back_shares)
constexpr std::uint32_t kNoShare = 0xffffffffu;  // a batch lane whose partner is a ghost

// The scalar law (dem_bodies.hpp's contact_force), the ledger chosen at run time: `ledger`, the
// energy dissipated too (else out.dissipated is 0, at no cost). The linear law's k_n is the pair's.
inline contact::ContactForces<double> contact_force(ContactLaw law, const LinearStiffness& linear, const PairCoefficients& pc,
                                                    const contact::ContactPoint<double>& in, double* xi, double dt,
                                                    bool ledger = false) {
  return ledger ? dem::contact_force<true>(law, linear, pc, in, xi, dt) : dem::contact_force<false>(law, linear, pc, in, xi, dt);
}

}  // namespace cascade::dem_detail
