// The sphere DEM on every SIMD target this CPU runs (core/simd_targets.hpp): a pile poured on a
// floor, Hertz–Mindlin with rolling friction and cohesion and the linear law, walled or periodic
// across x and y, ends in the same state, bit for bit, whichever target computed its contact
// batches and integrated it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/simd_targets.hpp"
#include "cascade/dem/dem_system.hpp"
#include "support/dem_pile.hpp"

namespace cascade {
namespace {

std::vector<std::uint64_t> pile_bits(ContactLaw law, bool periodic = false) {
  DemSystem sys = test::dense_pile({law, periodic, law == ContactLaw::kHertzMindlin});
  for (int step = 0; step < 4000; ++step) sys.step();
  EXPECT_GT(sys.contact_records().size(), periodic ? 20u : 50u);  // the batches did the work
  const DemSystem::State st = sys.state();
  if (periodic) {  // 30 mm a sphere along x in a box 30 mm wide: every one wrapped
    double vx = 0;
    for (std::size_t i = 0; i < st.particles.size(); ++i) {
      EXPECT_LT(st.particles.x[i], 0.03);
      vx += st.particles.vx[i] / double(st.particles.size());
    }
    EXPECT_GT(vx, 3.0);
  }
  std::vector<std::uint64_t> bits;
  for (const auto* a : {&st.particles.x, &st.particles.z, &st.particles.vx, &st.particles.wy})
    for (double v : *a) {
      std::uint64_t b;
      std::memcpy(&b, &v, 8);
      bits.push_back(b);
    }
  return bits;
}

TEST(DemSimdTargets, APileEndsInTheSameBitsOnEveryTarget) {
  const simd::Target before = simd::active_target();
  for (ContactLaw law : {ContactLaw::kHertzMindlin, ContactLaw::kLinear})
    for (bool periodic : {false, true}) {
      simd::set_active_target(simd::supported_targets().front());  // scalar where the build holds it
      const std::vector<std::uint64_t> scalar = pile_bits(law, periodic);
      for (simd::Target t : simd::supported_targets()) {
        simd::set_active_target(t);
        EXPECT_TRUE(pile_bits(law, periodic) == scalar)
            << simd::target_name(t) << (law == ContactLaw::kLinear ? ", linear" : ", Hertz") << (periodic ? ", periodic" : "");
      }
    }
  simd::set_active_target(before);
}

// The integrator's checks in lanes: the first slot that blew up or left the domain is the one the
// scalar loop names, wherever it sits in a vector (37 spheres: whole vectors and a tail).
std::string first_error(bool periodic, bool blow_up) {
  Material m;
  m.name = "steel";
  m.density = 7800;
  m.youngs_modulus = 2e8;
  m.poisson_ratio = 0.3;
  m.restitution = 0.5;
  m.friction = 0.3;
  DemSettings s;
  s.dt = 1e-5;
  s.materials = {m};
  s.domain = {{0, 0, 0}, {0.4, 0.1, 0.1}};
  s.periodic = {periodic, periodic, false};
  s.max_speed = 100;
  Particles p;
  for (std::uint32_t id = 0; id < 37; ++id) {
    const bool bad = id == 13 || id == 29 || id == 34;
    // Blowing up: faster than max_speed after the first step. Leaving: down through the open
    // bottom. The three together, in one step, in different vectors or lanes.
    const double vz = !bad ? 0.0 : blow_up ? -200.0 : -30.0;
    p.add(id, 1e-3, m, 0, {0.005 + 0.01 * id, 0.05, 0.05}, {periodic ? 3.0 : 0.0, 0.0, vz}, {0, 0, 0});
  }
  DemSystem sys(s, p);
  try {
    for (int i = 0; i < 2000; ++i) sys.step();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(DemSimdTargets, TheFirstParticleThatBlowsUpOrLeavesIsNamedOnEveryTarget) {
  const simd::Target before = simd::active_target();
  for (bool periodic : {false, true})
    for (bool blow_up : {false, true}) {
      simd::set_active_target(simd::supported_targets().front());
      const std::string scalar = first_error(periodic, blow_up);
      const std::string what = blow_up ? " blew up" : " left the domain";
      EXPECT_TRUE(scalar.find("particle 13" + what) != std::string::npos ||
                  scalar.find("particle 29" + what) != std::string::npos ||
                  scalar.find("particle 34" + what) != std::string::npos)
          << scalar;
      for (simd::Target t : simd::supported_targets()) {
        simd::set_active_target(t);
        EXPECT_EQ(first_error(periodic, blow_up), scalar) << simd::target_name(t);
      }
    }
  simd::set_active_target(before);
}

}  // namespace
}  // namespace cascade
