#include "cascade/dem/contact_law.hpp"

#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <utility>

namespace cascade {

const char* contact_law_name(ContactLaw law) {
  return law == ContactLaw::kHertzMindlin ? "hertz-mindlin" : "linear";
}

PairCoefficients pair_coefficients(ContactLaw law, const Material& a, const Material* b) {
  auto compliance = [](const Material& m) {
    return (1.0 - m.poisson_ratio * m.poisson_ratio) / m.youngs_modulus;
  };
  auto shear_compliance = [](const Material& m) {
    return 2.0 * (2.0 - m.poisson_ratio) * (1.0 + m.poisson_ratio) / m.youngs_modulus;
  };
  PairCoefficients c;
  c.e_star = 1.0 / (compliance(a) + (b ? compliance(*b) : 0.0));
  c.g_star = 1.0 / (shear_compliance(a) + (b ? shear_compliance(*b) : 0.0));
  c.restitution = b ? 0.5 * (a.restitution + b->restitution) : a.restitution;
  c.friction = b ? 0.5 * (a.friction + b->friction) : a.friction;
  c.rolling_friction = b ? 0.5 * (a.rolling_friction + b->rolling_friction) : a.rolling_friction;
  c.cohesion = b ? std::sqrt(a.cohesion_energy_density * b->cohesion_energy_density) : a.cohesion_energy_density;
  c.adhesion = b ? std::sqrt(a.work_of_adhesion * b->work_of_adhesion) : a.work_of_adhesion;
  auto mean = [&](double Material::*f) { return b ? 0.5 * (a.*f + b->*f) : a.*f; };
  c.bridge_volume = mean(&Material::liquid_volume);
  if (c.bridge_volume > 0.0 && mean(&Material::surface_tension) > 0.0) {
    const double theta = mean(&Material::contact_angle) * std::numbers::pi / 180.0;
    c.bridge_tension = 2.0 * std::numbers::pi * mean(&Material::surface_tension) * std::cos(theta);
    c.rupture = (1.0 + 0.5 * theta) * std::cbrt(c.bridge_volume);
  } else {
    c.bridge_volume = 0.0;
  }
  c.damping = restitution_damping(law, c.restitution);
  c.tangential_damping_ratio = std::sqrt(4.0 * c.g_star / c.e_star);
  return c;
}

double restitution_of_damping(ContactLaw law, double damping) {
  // Dimensionless impact: x(0) = 0, x'(0) = 1, force f = x^p + D x^q x', clamped at 0. The
  // contact ends when the force vanishes (then it stays zero until separation) or x returns
  // to 0. RK4 with a step far below the contact time (≈3.2 for Hertz, π for linear).
  const bool hertz = law == ContactLaw::kHertzMindlin;
  auto acceleration = [&](double x, double v) {
    if (x <= 0.0) return 0.0;
    const double f = hertz ? x * std::sqrt(x) + damping * std::sqrt(std::sqrt(x)) * v
                           : x + damping * v;
    return f > 0.0 ? -f : 0.0;
  };
  constexpr double h = 1e-4;
  double x = 0.0, v = 1.0;
  for (int step = 0; step < 2'000'000; ++step) {
    const double k1x = v, k1v = acceleration(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acceleration(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acceleration(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acceleration(x + h * k3x, v + h * k3v);
    x += h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (v < 0.0 && (x <= 0.0 || acceleration(x, v) == 0.0)) return -v;
  }
  return 0.0;  // overdamped: never separates within the horizon
}

double restitution_damping(ContactLaw law, double e) {
  if (e >= 1.0) return 0.0;
  // Each call integrates some 70 impacts (about 0.1 s): the answers are remembered, since a
  // run asks for the same few (law, e) for every system it builds (a World builds three).
  static std::mutex mutex;
  static std::map<std::pair<int, double>, double> known;
  const std::pair<int, double> key{static_cast<int>(law), e};
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (const auto it = known.find(key); it != known.end()) return it->second;
  }
  double lo = 0.0, hi = 1.0;
  while (restitution_of_damping(law, hi) > e && hi < 1e3) hi *= 2.0;
  for (int it = 0; it < 60 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (restitution_of_damping(law, mid) > e ? lo : hi) = mid;
  }
  const double damping = 0.5 * (lo + hi);
  const std::lock_guard<std::mutex> lock(mutex);
  known.emplace(key, damping);
  return damping;
}

double rayleigh_time_step(double radius, const Material& m) {
  const double g = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(m.density / g) / (0.1631 * m.poisson_ratio + 0.8766);
}

double contact_elastic_energy(ContactLaw law, const LinearStiffness& linear, const PairCoefficients& c, double delta,
                              double r_star, double m_star) {
  if (!(delta > 0.0)) return 0.0;  // apart (a liquid bridge, a JKR neck): no solid overlap
  if (law == ContactLaw::kHertzMindlin) return 0.4 * (4.0 / 3.0) * c.e_star * std::sqrt(r_star) * std::pow(delta, 2.5);
  return 0.5 * linear_normal_stiffness(linear, c, r_star, m_star) * delta * delta;
}

}  // namespace cascade
