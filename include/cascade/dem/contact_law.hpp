#pragma once
/// \file Materials and the two contact laws for spheres: Hertz–Mindlin and linear
/// spring-dashpot (Cundall & Strack). See docs/dem.md for the formulas and their sources.

#include <cmath>
#include <string>

#include "cascade/core/hd.hpp"

namespace cascade {

/// Material of particles or walls, SI units.
struct Material {
  std::string name;
  double density = 0.0;          ///< kg/m³
  double youngs_modulus = 0.0;   ///< Pa
  double poisson_ratio = 0.0;    ///< in (-1, 0.5)
  double restitution = 0.5;      ///< coefficient of normal restitution e in (0, 1]
  double friction = 0.0;         ///< Coulomb sliding friction μ >= 0
  double rolling_friction = 0.0; ///< rolling friction μ_r >= 0 (constant directional torque)
  /// Simplified JKR cohesion (LIGGGHTS' `cohesion sjkr`): an attraction k·A over the contact
  /// area A while in contact, k the cohesion energy density [J/m³]; 0: none.
  double cohesion_energy_density = 0.0;
  /// A liquid bridge between wet surfaces (Willett et al. 2000): the liquid's surface tension
  /// γ [N/m], its contact angle θ [degrees] and the volume of one bridge V [m³]; 0 volume: dry.
  double surface_tension = 0.0;
  double contact_angle = 0.0;
  double liquid_volume = 0.0;
  /// JKR adhesion (Johnson, Kendall & Roberts 1971): the work of adhesion w = Δγ [J/m²] (for
  /// two surfaces of one solid, twice its surface energy); the pull-off force is 1.5 π w R*.
  /// 0: none. Hertz–Mindlin law only.
  double work_of_adhesion = 0.0;
};

enum class ContactLaw { kHertzMindlin, kLinear };

/// The law's name in scene files: "hertz-mindlin" | "linear".
[[nodiscard]] const char* contact_law_name(ContactLaw law);

/// Settings of the linear law: stiffness given, or derived from the materials (0).
struct LinearStiffness {
  double normal = 0.0;             ///< k_n [N/m]; 0: derived from E* at the characteristic speed
  double tangential_ratio = 2.0 / 7.0;  ///< k_t / k_n
  double characteristic_speed = 1.0;    ///< impact speed [m/s] used to derive k_n
};

/// Everything a contact between two bodies needs that does not change during a contact, for
/// one pair of materials. A rigid wall is a body with infinite stiffness and mass.
struct PairCoefficients {
  double e_star = 0.0;  ///< effective Young's modulus E*
  double g_star = 0.0;  ///< effective shear modulus G*
  double restitution = 1.0;
  double friction = 0.0;
  double rolling_friction = 0.0;
  /// Dimensionless damping that yields exactly `restitution` for this law (see docs/dem.md).
  double damping = 0.0;
  /// Hertz–Mindlin: tangential over normal damping, sqrt(k_t / S_n) = sqrt(4 G* / E*).
  double tangential_damping_ratio = 0.0;
  /// SJKR cohesion energy density k [J/m³] of the pair: sqrt(k_a k_b); a's own against a rigid wall.
  double cohesion = 0.0;
  /// The liquid bridge (means of the two materials; a's own against a rigid wall): 2π γ cos θ,
  /// the bridge volume V and the rupture distance (1 + θ/2) V^{1/3} (Lian et al. 1993).
  double bridge_tension = 0.0;
  double bridge_volume = 0.0;
  double rupture = 0.0;
  /// JKR work of adhesion w of the pair [J/m²]: sqrt(w_a w_b); a's own against a rigid wall.
  double adhesion = 0.0;
};

/// Coefficients for materials a and b (b == nullptr: a rigid wall that only contributes its
/// geometry). Restitution and friction coefficients are the arithmetic means of the two, the
/// cohesion energy density the geometric mean.
[[nodiscard]] PairCoefficients pair_coefficients(ContactLaw law, const Material& a,
                                                 const Material* b);

/// The dimensionless damping D for which the law, with the normal force clamped at zero
/// (no attraction), gives the coefficient of restitution e: for Hertz,
/// x'' = -x^{3/2} - D x^{1/4} x'; for the linear law, x'' = -x - D x'. The coefficient of
/// restitution of both depends on D alone, not on the impact speed, so D is solved for once
/// by bisection on an accurate integration of the dimensionless impact.
[[nodiscard]] double restitution_damping(ContactLaw law, double e);

/// Coefficient of restitution of the dimensionless impact with damping D (inverse of the above).
[[nodiscard]] double restitution_of_damping(ContactLaw law, double damping);

/// Rayleigh time step of a sphere: π r sqrt(ρ/G) / (0.1631 ν + 0.8766).
[[nodiscard]] double rayleigh_time_step(double radius, const Material& m);

/// Elastic energy stored in a contact at overlap delta (statistics): Hertz's (2/5) F_n δ, or the
/// linear spring's ½ k_n δ²; 0 apart (δ <= 0).
[[nodiscard]] double contact_elastic_energy(ContactLaw law, const LinearStiffness& linear, const PairCoefficients& c,
                                            double delta, double r_star, double m_star);

/// Linear law's normal stiffness for a pair (derived or given); also in device code.
[[nodiscard]] CASCADE_HD inline double linear_normal_stiffness(const LinearStiffness& s, const PairCoefficients& c,
                                                               double r_star, double m_star) {
  if (s.normal > 0.0) return s.normal;
  // The linear spring whose maximum overlap at the characteristic speed equals Hertz's
  // (as LIGGGHTS derives it): k = 16/15 sqrt(R*) E* (15 m* V² / (16 sqrt(R*) E*))^{1/5}.
  const double a = std::sqrt(r_star) * c.e_star;
  const double v = s.characteristic_speed;
  return 16.0 / 15.0 * a * std::pow(15.0 * m_star * v * v / (16.0 * a), 0.2);
}

}  // namespace cascade
