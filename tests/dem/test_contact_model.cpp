// The contact evaluators (dem/contact_model.hpp) tested directly: the SIMD instantiation
// against the scalar one lane by lane, bit for bit, over random contacts that stick, slide,
// separate, roll and start with or without a spring; and the physics of each sub-model
// (Hertz's force, the linear spring, the cone, no pull, the rolling limiter).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "cascade/core/simd.hpp"
#include "cascade/dem/contact_model.hpp"

namespace cascade {
namespace {

using contact::Coefficients;
using contact::ContactPoint;
using contact::Lanes3;
using simd::Vec;
constexpr std::size_t kLanes = Vec::kLanes;

// One random contact, as a caller would build it, with its coefficients and its spring.
struct Case {
  ContactPoint<double> p;
  Coefficients<double> c;
  Lanes3<double> spring;
};

// extras: rolling friction, SJKR cohesion, liquid bridges and JKR adhesion on some pairs, and
// pairs apart within a bridge's reach or a JKR neck's, attached or not (only the kExtras law
// sees those).
Case random_case(std::mt19937_64& rng, bool extras = true) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  Case k;
  const double r1 = 1e-3 * (0.5 + pos(rng)), r2 = 1e-3 * (0.5 + pos(rng));
  const bool wet = extras && pos(rng) < 0.4, apart = wet && pos(rng) < 0.5;
  const bool jkr = extras && !wet && pos(rng) < 0.4, neck = jkr && pos(rng) < 0.5;
  // A JKR neck (w up to 0.05 J/m², E* ~ 1e8 Pa) breaks at gaps of about 1e-7 m: some beyond.
  const double overlap = apart ? -1e-4 * pos(rng) : neck ? -1.5e-7 * pos(rng) : 1e-5 * pos(rng);
  Lanes3<double> d{u(rng), u(rng), u(rng)};
  const double len = std::sqrt(contact::dot(d, d));
  const double dist = r1 + r2 - overlap;
  d = {d.x / len * dist, d.y / len * dist, d.z / len * dist};
  auto vec = [&](double s) { return Lanes3<double>{s * u(rng), s * u(rng), s * u(rng)}; };
  const double inv_mass = 1.0 / (2500 * 4.19 * r1 * r1 * r1), inv_mass2 = 1.0 / (2500 * 4.19 * r2 * r2 * r2);
  k.p = contact::sphere_pair<double>(d, contact::dot(d, d), vec(0.5), vec(300.0), r1, inv_mass,
                                     inv_mass / (0.4 * r1 * r1), vec(0.5), vec(300.0), r2, inv_mass2,
                                     inv_mass2 / (0.4 * r2 * r2));
  k.p.linear_kn = 1e4 * (0.5 + pos(rng));
  const double rolling = pos(rng) < 0.3 ? 0.0 : 0.1 * pos(rng);  // some pairs without
  const double cohesion = pos(rng) < 0.5 ? 0.0 : 1e5 * pos(rng);  // SJKR on half of them
  k.c = {1e8 * (0.5 + pos(rng)), 4e7 * (0.5 + pos(rng)), 0.5 * pos(rng), 0.8 + 0.1 * pos(rng), 0.6 * pos(rng),
         rolling, cohesion};
  if (pos(rng) < 0.3) k.p.lever_b = 0.0;  // a wall or a mesh face: the plane's contact area
  if (wet) k.c.bridge_tension = 0.45 * pos(rng), k.c.bridge_volume = 1e-12 * (0.5 + pos(rng)), k.c.rupture = 8e-5;
  if (jkr) k.c.adhesion = 0.05 * pos(rng);
  // Springs: none (a new contact), small (sticks), or long (slides: beyond the cone); a JKR
  // contact may be marked attached with a zero spring.
  const double kind = pos(rng);
  const double scale = kind < 0.25 ? 0.0 : kind < 0.6 ? 1e-8 : 1e-4;
  k.spring = vec(scale);
  if (jkr && kind < 0.12) k.spring = {-0.0, 0.0, 0.0};
  return k;
}

double lane(const Vec& v, std::size_t l) {
  alignas(64) double x[kLanes];
  v.store(x);
  return x[l];
}

// kLanes cases into one SIMD point: each field from its lane.
template <class F>
Vec pack(const Case* cases, F field) {
  alignas(64) double x[kLanes];
  for (std::size_t l = 0; l < kLanes; ++l) x[l] = field(cases[l]);
  return Vec::load(x);
}

template <ContactLaw kLaw, bool kExtras>
void expect_simd_equals_scalar(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  constexpr double kDt = 1e-6, kRatio = 2.0 / 7.0;
  for (int round = 0; round < 500; ++round) {
    Case cases[kLanes];
    for (auto& c : cases) c = random_case(rng, kExtras);
#define CASCADE_PACK(expr) pack(cases, [](const Case& k) { return k.expr; })
    ContactPoint<Vec> p;
    p.delta = CASCADE_PACK(p.delta);
    p.n = {CASCADE_PACK(p.n.x), CASCADE_PACK(p.n.y), CASCADE_PACK(p.n.z)};
    p.v_rel = {CASCADE_PACK(p.v_rel.x), CASCADE_PACK(p.v_rel.y), CASCADE_PACK(p.v_rel.z)};
    p.w_rel = {CASCADE_PACK(p.w_rel.x), CASCADE_PACK(p.w_rel.y), CASCADE_PACK(p.w_rel.z)};
    p.r_star = CASCADE_PACK(p.r_star), p.m_star = CASCADE_PACK(p.m_star);
    p.lever_a = CASCADE_PACK(p.lever_a), p.lever_b = CASCADE_PACK(p.lever_b);
    p.inv_inertia_sum = CASCADE_PACK(p.inv_inertia_sum), p.linear_kn = CASCADE_PACK(p.linear_kn);
    Coefficients<Vec> c{CASCADE_PACK(c.e_star), CASCADE_PACK(c.g_star), CASCADE_PACK(c.damping),
                        CASCADE_PACK(c.tangential_damping_ratio), CASCADE_PACK(c.friction),
                        CASCADE_PACK(c.rolling_friction), CASCADE_PACK(c.cohesion),
                        CASCADE_PACK(c.bridge_tension), CASCADE_PACK(c.bridge_volume), CASCADE_PACK(c.rupture),
                        CASCADE_PACK(c.adhesion)};
    Lanes3<Vec> spring{CASCADE_PACK(spring.x), CASCADE_PACK(spring.y), CASCADE_PACK(spring.z)};
#undef CASCADE_PACK
    const auto wide = contact::evaluate<kLaw, kExtras>(p, c, kRatio, kDt, spring);
    for (std::size_t l = 0; l < kLanes; ++l) {
      const Case& k = cases[l];
      const auto one = contact::evaluate<kLaw, kExtras>(k.p, k.c, kRatio, kDt, k.spring);
      const double scalar[] = {one.fn, one.force.x, one.force.y, one.force.z, one.torque_a.x, one.torque_a.y,
                               one.torque_a.z, one.torque_b.x, one.torque_b.y, one.torque_b.z, one.spring.x,
                               one.spring.y, one.spring.z, one.dissipated};
      const Vec* simd_values[] = {&wide.fn, &wide.force.x, &wide.force.y, &wide.force.z,
                                  &wide.torque_a.x, &wide.torque_a.y, &wide.torque_a.z, &wide.torque_b.x,
                                  &wide.torque_b.y, &wide.torque_b.z, &wide.spring.x, &wide.spring.y,
                                  &wide.spring.z, &wide.dissipated};
      for (std::size_t q = 0; q < std::size(scalar); ++q)
        ASSERT_EQ(std::bit_cast<std::uint64_t>(scalar[q]), std::bit_cast<std::uint64_t>(lane(*simd_values[q], l)))
            << "round " << round << " lane " << l << " value " << q;
    }
  }
}

TEST(ContactModel, SimdGivesTheScalarBitsHertzMindlin) { expect_simd_equals_scalar<ContactLaw::kHertzMindlin, true>(1); }
TEST(ContactModel, SimdGivesTheScalarBitsLinear) { expect_simd_equals_scalar<ContactLaw::kLinear, true>(2); }
TEST(ContactModel, SimdGivesTheScalarBitsWithoutRolling) { expect_simd_equals_scalar<ContactLaw::kHertzMindlin, false>(3); }

// A contact at rest: the normal force is the elastic one of each model, and nothing else.
TEST(ContactModel, AtRestTheNormalForceIsTheElasticOne) {
  ContactPoint<double> p{};
  p.delta = 2e-6, p.n = {0, 0, 1}, p.r_star = 1e-3, p.m_star = 1e-5, p.lever_a = 1e-3, p.lever_b = 1e-3;
  p.inv_inertia_sum = 1e6, p.linear_kn = 3e4;
  const Coefficients<double> c{1e8, 4e7, 0.3, 0.9, 0.5, 0.1, 0.0};
  Lanes3<double> spring{0, 0, 0};
  const auto hertz = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 2.0 / 7.0, 1e-6, spring);
  EXPECT_NEAR(hertz.fn, 4.0 / 3.0 * 1e8 * std::sqrt(1e-3) * std::pow(2e-6, 1.5), 1e-12 * hertz.fn);
  EXPECT_EQ(hertz.force.z, -hertz.fn);  // pushes A away from B
  EXPECT_EQ(hertz.force.x, 0.0);
  EXPECT_EQ(hertz.torque_a.x, 0.0);
  const auto linear = contact::evaluate<ContactLaw::kLinear, true>(p, c, 2.0 / 7.0, 1e-6, spring);
  EXPECT_DOUBLE_EQ(linear.fn, 3e4 * 2e-6);
}

// Separating fast: the dashpot would pull, the law gives zero.
TEST(ContactModel, AContactNeverPulls) {
  ContactPoint<double> p{};
  p.delta = 1e-7, p.n = {0, 0, 1}, p.v_rel = {0, 0, 10.0}, p.r_star = 1e-3, p.m_star = 1e-5;
  p.lever_a = p.lever_b = 1e-3, p.inv_inertia_sum = 1e6, p.linear_kn = 3e4;
  const Coefficients<double> c{1e8, 4e7, 0.5, 0.9, 0.5, 0.0, 0.0};
  Lanes3<double> spring{0, 0, 0};
  EXPECT_EQ((contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 2.0 / 7.0, 1e-6, spring).fn), 0.0);
  EXPECT_EQ((contact::evaluate<ContactLaw::kLinear, true>(p, c, 2.0 / 7.0, 1e-6, spring).fn), 0.0);
}

// Gross sliding: the tangential force lies on the cone, along B's slip past A (so against A's
// slip past B), and the spring alone
// holds it (|k_t ξ| = μ F_n).
TEST(ContactModel, SlidingPutsTheForceOnTheConeAgainstTheSlip) {
  ContactPoint<double> p{};
  p.delta = 2e-6, p.n = {0, 0, 1}, p.v_rel = {-3.0, 0, 0}, p.r_star = 1e-3, p.m_star = 1e-5;
  p.lever_a = p.lever_b = 1e-3, p.inv_inertia_sum = 1e6;
  const Coefficients<double> c{1e8, 4e7, 0.3, 0.9, 0.4, 0.0, 0.0};
  Lanes3<double> spring{0, 0, 0};
  double fn = 0;
  for (int s = 0; s < 50; ++s) {
    const auto out = contact::evaluate<ContactLaw::kHertzMindlin, false>(p, c, 2.0 / 7.0, 1e-6, spring);
    fn = out.fn;
    spring = out.spring;
    const double ft = std::hypot(out.force.x, out.force.y);
    EXPECT_LE(ft, 0.4 * fn * (1 + 1e-12));
    EXPECT_LT(out.force.x, 0.0) << "B slides along -x past A: friction drags A along -x too";
  }
  const double kt = 8.0 * 4e7 * std::sqrt(1e-3 * 2e-6);
  EXPECT_NEAR(kt * std::hypot(spring.x, spring.y), 0.4 * fn, 1e-9 * fn);
}

// Rolling: the torque opposes the relative spin and is capped so that one step cannot reverse it.
TEST(ContactModel, RollingTorqueOpposesTheSpinAndCannotReverseIt) {
  ContactPoint<double> p{};
  p.delta = 2e-6, p.n = {0, 0, 1}, p.r_star = 1e-3, p.m_star = 1e-5, p.lever_a = p.lever_b = 1e-3;
  p.inv_inertia_sum = 1e6, p.w_rel = {0, 2.0, 0};
  const Coefficients<double> c{1e8, 4e7, 0.3, 0.9, 0.4, 0.5, 0.0};
  Lanes3<double> spring{0, 0, 0};
  const double dt = 1e-6;
  const auto out = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 2.0 / 7.0, dt, spring);
  EXPECT_NEAR(out.torque_a.y, -0.5 * 1e-3 * out.fn, 1e-12 * out.fn);
  EXPECT_EQ(out.torque_b.y, -out.torque_a.y);
  p.w_rel = {0, 1e-9, 0};  // nearly stopped: the cap w / (dt Σ1/I) binds
  spring = {0, 0, 0};
  const auto capped = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 2.0 / 7.0, dt, spring);
  EXPECT_NEAR(-capped.torque_a.y * dt * p.inv_inertia_sum, 1e-9, 1e-21);
}

}  // namespace
}  // namespace cascade
