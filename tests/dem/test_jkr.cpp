// JKR adhesion (Johnson, Kendall & Roberts 1971): the law against the theory's parametric form
// — δ = a²/R − √(2π w a / E*), F = 4 E* a³ / (3R) − √(8π w E* a³) — its pull-off force
// 1.5 π w R* and zero-load radius a0 = (9π w R*² / (2 E*))^{1/3}; the hysteresis (a contact
// forms at touch and holds apart until δc); and in a run: a sphere settles on a wall at the
// zero-load overlap a0²/(3R), is pulled off by a slowly growing load at 1.5 π w R, and a neck
// held apart resumes bit for bit from a checkpoint and with a rebuild at every step.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>

#include "cascade/core/parallel.hpp"
#include "cascade/dem/contact_model.hpp"
#include "cascade/dem/dem_system.hpp"

namespace cascade {
namespace {

using contact::Coefficients;
using contact::Lanes3;
constexpr double kPi = std::numbers::pi;

Material sticky(double w) {
  Material m;
  m.name = "sticky";
  m.density = 2500;
  m.youngs_modulus = 1e7;
  m.poisson_ratio = 0.3;
  m.restitution = 0.3;
  m.friction = 0.5;
  m.work_of_adhesion = w;
  return m;
}

// The normal force along the normal from A (a sphere) into B at overlap δ, at rest.
double normal_force(const Coefficients<double>& c, double r, double delta, Lanes3<double> spring,
                    Lanes3<double>* spring_out = nullptr) {
  const auto p = contact::sphere_on_fixed<double>(delta, {0, 0, 1}, {0, 0, 0}, {0, 0, 0}, r, 1e5, 1e9);
  const auto out = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 0.0, 1e-6, spring);
  if (spring_out) *spring_out = out.spring;
  return out.force.z;  // +z: away from the wall below (repulsion)
}

constexpr Lanes3<double> kMarked{-0.0, 0.0, 0.0};  // attached, no tangential spring

TEST(Jkr, TheLawIsJohnsonKendallAndRobertsForceAndRadius) {
  const double r = 1e-3, w = 0.05;
  const PairCoefficients pc = pair_coefficients(ContactLaw::kHertzMindlin, sticky(w), nullptr);
  EXPECT_EQ(pc.adhesion, w);
  const auto c = Coefficients<double>::of(pc);
  const double e = pc.e_star;
  const double a0 = std::cbrt(9 * kPi * w * r * r / (2 * e));
  // The parametric curve: for contact radii a from the break to 3 a0, the overlap and force.
  for (double t : {0.40, 0.55, 0.63, 0.8, 1.0, 1.3, 2.0, 3.0}) {
    const double a = t * a0;
    const double delta = a * a / r - std::sqrt(2 * kPi * w * a / e);
    const double force = 4 * e * a * a * a / (3 * r) - std::sqrt(8 * kPi * w * e * a * a * a);
    if (a < a0 * std::pow(6.0, -2.0 / 3.0)) continue;  // the unstable branch below the break
    const auto j = contact::jkr_normal<double>(delta, r, c, true);
    EXPECT_TRUE(j.attached) << t;
    EXPECT_NEAR(j.a, a, 1e-9 * a0) << t;
    EXPECT_NEAR(normal_force(c, r, delta, kMarked), force, 1e-9 * 1.5 * kPi * w * r) << t;
  }
  // Zero load: δ0 = a0² / (3R), contact radius a0.
  const double delta0 = a0 * a0 / (3 * r);
  EXPECT_NEAR(contact::jkr_normal<double>(delta0, r, c, true).a, a0, 1e-12 * a0);
  EXPECT_NEAR(normal_force(c, r, delta0, kMarked), 0.0, 1e-12 * w * r);
  // The pull-off force: the minimum of the curve over a fine sweep, −1.5 π w R.
  double least = 0;
  for (int k = 0; k <= 4000; ++k) least = std::min(least, normal_force(c, r, (-0.27 + 0.35 * k / 4000.0) * a0 * a0 / r, kMarked));
  EXPECT_NEAR(least, -1.5 * kPi * w * r, 1e-4 * 1.5 * kPi * w * r);
}

TEST(Jkr, AContactFormsAtTouchAndHoldsApartUntilTheNeckBreaks) {
  const double r = 1e-3, w = 0.05;
  const PairCoefficients pc = pair_coefficients(ContactLaw::kHertzMindlin, sticky(w), nullptr);
  const auto c = Coefficients<double>::of(pc);
  const double unit = std::pow(9 * kPi * w * r * r / (2 * pc.e_star), 2.0 / 3.0) / r;  // a0² / R
  const double breaks = 0.75 * std::cbrt(kPi * kPi * w * w * r / (pc.e_star * pc.e_star));
  EXPECT_NEAR(-contact::kJkrBreak * unit, breaks, 1e-12 * breaks);
  Lanes3<double> out;
  // Approaching, apart: nothing, and no mark.
  EXPECT_EQ(normal_force(c, r, -0.1 * unit, {0, 0, 0}, &out), 0.0);
  EXPECT_FALSE(contact::spring_marked(out));
  // Touching: attached (pulled by the neck at small overlap), marked.
  EXPECT_LT(normal_force(c, r, 0.01 * unit, {0, 0, 0}, &out), 0.0);
  EXPECT_TRUE(contact::spring_marked(out));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(out.x), std::bit_cast<std::uint64_t>(-0.0));
  // Attached, drawn apart: the neck pulls until δc, then lets go.
  EXPECT_LT(normal_force(c, r, -0.1 * unit, kMarked, &out), 0.0);
  EXPECT_TRUE(contact::spring_marked(out));
  EXPECT_LT(normal_force(c, r, -0.27 * unit, kMarked, &out), 0.0);
  EXPECT_EQ(normal_force(c, r, -0.28 * unit, kMarked, &out), 0.0);
  EXPECT_FALSE(contact::spring_marked(out));
  // The partner's view of a mark (negated) is still a mark.
  EXPECT_TRUE(contact::spring_marked(Lanes3<double>{0.0, -0.0, -0.0}));
  // The Coulomb cone scales with |F + 3π w R| (Thornton & Yin): at zero load a long spring is
  // held at μ 3π w R.
  const auto p = contact::sphere_on_fixed<double>(unit / 3, {0, 0, 1}, {0, 0, 0}, {0, 0, 0}, r, 1e5, 1e9);
  const auto slide = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 0.0, 1e-6, {1e-3, 0, 0});
  EXPECT_NEAR(std::hypot(slide.force.x, slide.force.y), pc.friction * 3 * kPi * w * r, 1e-9 * w * r);
}

// One sphere of radius r above a floor at z = 0 (no gravity), touching it by `overlap`.
DemSystem on_floor(double w, double r, double overlap, double dt = 1e-6) {
  DemSettings s;
  s.dt = dt;
  s.gravity = {0, 0, 0};
  s.materials = {sticky(w)};
  s.domain = {{-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  Particles p;
  p.add(0, r, s.materials[0], 0, {0, 0, r - overlap}, {0, 0, 0}, {0, 0, 0});
  return DemSystem(s, p);
}

TEST(Jkr, ASphereSettlesAtZeroLoadAndAGrowingPullTakesItOffAtOneAndAHalfPiWR) {
  const double r = 1e-3, w = 0.05;
  const PairCoefficients pc = pair_coefficients(ContactLaw::kHertzMindlin, sticky(w), nullptr);
  const double a0 = std::cbrt(9 * kPi * w * r * r / (2 * pc.e_star));
  const double delta0 = a0 * a0 / (3 * r);
  // Touching lightly, no load: the neck draws it in to the zero-load overlap.
  DemSystem sys = on_floor(w, r, 0.1 * delta0);
  for (int s = 0; s < 40000; ++s) sys.step();
  EXPECT_NEAR(r - sys.state().particles.z[0], delta0, 0.01 * delta0);
  // Pulled away by a growing load, slowly near the pull-off force (quasi-static: to 0.95 of it
  // in 0.05 s, then 0.1 of it in 0.2 s, the contact's period being 0.7 ms): it lets go there.
  // Past the force's minimum the neck is unstable, but it takes the sphere a while to get
  // away: the load it is seen to go at (beyond the breaking gap) is a little larger.
  const double mass = 2500 * 4.0 / 3.0 * kPi * r * r * r, pull_off = 1.5 * kPi * w * r;
  const double breaks = 0.75 * std::cbrt(kPi * kPi * w * w * r / (pc.e_star * pc.e_star));
  double load_at_break = -1;
  for (int s = 1; s <= 300000 && load_at_break < 0; ++s) {
    const double load = s <= 50000 ? 0.95 * pull_off * s / 50000.0 : pull_off * (0.95 + 0.1 * (s - 50000) / 200000.0);
    sys.set_gravity({0, 0, load / mass});
    sys.step();
    if (sys.state().particles.z[0] - r > breaks) load_at_break = load;
  }
  EXPECT_NEAR(load_at_break, pull_off, 0.01 * pull_off);
}

TEST(Jkr, ANeckHeldApartResumesBitForBitAndSurvivesRebuilds) {
  // Two elastic spheres along x meet slowly and stick (the neck's work is more than their
  // energy); they ring about the zero-load overlap, through overlaps below zero where only the mark (a zero spring:
  // head-on) says they are attached. Checkpointed there, the run resumes with the same bits,
  // and a run rebuilding its list at every step (springs carried by id) gives them too.
  auto make = [](bool rebuild_every_step) {
    DemSettings s;
    s.dt = 1e-6;
    s.materials = {sticky(0.05)};
    s.materials[0].restitution = 1.0;  // undamped: it rings on, out past the touching point
    s.domain = {{-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}};
    s.rebuild_every_step = rebuild_every_step;
    Particles p;
    const double r = 1e-3;
    p.add(0, r, s.materials[0], 0, {-r - 1e-7, 0, 0}, {2e-4, 0, 0}, {0, 0, 0});
    p.add(1, r, s.materials[0], 0, {r + 1e-7, 0, 0}, {-2e-4, 0, 0}, {0, 0, 0});
    return DemSystem(s, p);
  };
  DemSystem whole = make(false), every = make(true);
  const double r = 1e-3;
  int apart_steps = 0;
  std::optional<DemSystem::State> saved;
  for (int s = 0; s < 6000; ++s) {
    whole.step(), every.step();
    const auto st = whole.state();
    const double gap = st.particles.x[1] - st.particles.x[0] - 2 * r;
    if (s > 1000 && gap > 0) {
      ++apart_steps;
      if (!saved) saved = st;
    }
  }
  ASSERT_GT(apart_steps, 0) << "the neck never held them apart: the test would not test the mark";
  const auto a = whole.state(), b = every.state();
  EXPECT_EQ(a.particles.x, b.particles.x);
  EXPECT_EQ(a.particles.vx, b.particles.vx);
  EXPECT_LT(a.particles.x[1] - a.particles.x[0] - 2 * r, 1e-6) << "still together";
  // Resumed from the state held apart.
  DemSystem resumed = make(false);
  const std::uint64_t from = saved->step;
  resumed.restore(*saved);
  for (std::uint64_t s = from; s < 6000; ++s) resumed.step();
  EXPECT_EQ(resumed.state().particles.x, a.particles.x);
  EXPECT_EQ(resumed.state().particles.vx, a.particles.vx);
}

}  // namespace
}  // namespace cascade
