// The particle models on every SIMD target this CPU runs (core/simd_targets.hpp): SPH (weakly
// compressible with walls and a moving sphere, and IISPH) and spring-mass water end in the same
// state, bit for bit, whichever target computed their loops over partners (eight lanes on every
// target, sums closed by one tree).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <vector>

#include "cascade/core/simd_targets.hpp"
#include "models/model_scenes.hpp"

namespace cascade::models {
namespace {

std::vector<std::uint64_t> bits_of(const ModelState& st) {
  std::vector<std::uint64_t> bits;
  for (const auto* a : {&st.particles.x, &st.particles.z, &st.particles.vx, &st.particles.vz})
    for (double v : *a) {
      std::uint64_t b;
      std::memcpy(&b, &v, 8);
      bits.push_back(b);
    }
  return bits;
}

// The same run on every supported target, compared with the lowest's.
void expect_the_same_bits_on_every_target(const std::function<ModelState()>& run, const char* what) {
  const simd::Target before = simd::active_target();
  simd::set_active_target(simd::supported_targets().front());
  const std::vector<std::uint64_t> reference = bits_of(run());
  for (simd::Target t : simd::supported_targets()) {
    simd::set_active_target(t);
    EXPECT_TRUE(bits_of(run()) == reference) << what << " on " << simd::target_name(t);
  }
  simd::set_active_target(before);
}

TEST(ModelSimdTargets, SphWithWallsAndASphereEndsInTheSameBitsOnEveryTarget) {
  expect_the_same_bits_on_every_target([] {
    SphSystem dam = test::dam_break(0.146, 6);
    SphSettings s = dam.settings();
    ParticleSet p;
    test::fill_block(p, {0, 0, 0}, {0.146, s.domain.box.max[1], 0.146}, s.spacing);
    Solid ball;
    ball.centre = {0.21, 0.5 * s.domain.box.max[1], 0.07};
    ball.velocity = {-0.2, 0, 0};
    ball.radius = 0.05;
    SphSystem sys(s, p, std::span<const Solid>(&ball, 1));
    for (int i = 0; i < 60; ++i) sys.step();
    return sys.state();
  }, "SPH dam break with a sphere");
}

TEST(ModelSimdTargets, IisphEndsInTheSameBitsOnEveryTarget) {
  expect_the_same_bits_on_every_target([] {
    SphSettings s;
    s.spacing = 0.01;
    s.sound_speed = 20;
    s.domain.box = {{0, 0, 0}, {0.1, 0.1, 0.1}};
    s.domain.periodic = {true, true, true};
    s.solver = SphSettings::Solver::kIisph;
    s.dt = 10 * 0.25 * 0.5 * 0.03 / 20;
    ParticleSet p;
    test::fill_block(p, {0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
    p.vx[0] = 0.1, p.vz[7] = -0.05;
    SphSystem sys(s, p);
    for (int i = 0; i < 10; ++i) sys.step();
    return sys.state();
  }, "IISPH");
}

TEST(ModelSimdTargets, SpringMassWaterEndsInTheSameBitsOnEveryTarget) {
  expect_the_same_bits_on_every_target([] {
    SpringMassSettings s;
    s.radius = 0.01;
    s.spring = 8000, s.damping = 0.5, s.shear = 0.5, s.attraction = 20;
    s.gravity = {0, 0, -9.81};
    s.domain.box = {{0, 0, 0}, {0.3, 0.3, 0.4}};
    s.domain.periodic = {true, true, false};
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    s.dt = 5e-5;
    ParticleSet p;
    test::fill_block(p, {0.0, 0.0, 0.0}, {0.3, 0.3, 0.12}, 0.021);
    for (std::size_t i = 0; i < p.size(); ++i)  // every particle its own way: contacts everywhere
      p.vx[i] = 0.3 * std::sin(1.3 * double(i)), p.vz[i] = 0.3 * std::cos(0.7 * double(i));
    SpringMassSystem sys(s, p);
    for (int i = 0; i < 300; ++i) sys.step();
    EXPECT_GT(sys.stats().contacts, p.size() / 4);
    return sys.state();
  }, "spring-mass water");
}

}  // namespace
}  // namespace cascade::models
