// Seed 000's fire particles' bodies (models/fire_bodies.hpp) on the host, through the emulated
// device backend (gpu/host_emulation.hpp: its own copy of the particles, the bodies through
// host_launch, backwards): a campfire with a puff, wind and curl-noise turbulence ends in the CPU
// step's bits — moves, deaths by age and by leaving the domain kept in order, births appended from
// the host's random streams, the sorts into grid order every 16 steps — and a particle that is
// not finite stops the run with the CPU's message.
#include <gtest/gtest.h>

#include <memory>
#include <span>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/gpu/host_emulation.hpp"
#include "cascade/models/fire.hpp"
#include "support/error_message.hpp"
#include "support/same_bits.hpp"

namespace cascade::models {
namespace {

FireSettings campfire() {
  FireSettings s;
  s.dt = 0.01;
  s.wind = {0.4, 0.1, 0};
  s.turbulence = 0.3, s.turbulence_scale = 0.2;
  s.cell_size = 0.05;
  s.domain.box = {{-0.6, -1, 0}, {0.6, 1, 1.2}};  // the wind blows smoke out at x = 0.6, buoyancy at the top
  Emitter fire;
  fire.kind = EmitterKind::kDisc;
  fire.position = {0, 0, 0.05}, fire.radius = 0.2;
  fire.rate = 3000, fire.lifetime = 1.5, fire.temperature = 1200, fire.velocity = {0, 0, 0.5}, fire.velocity_spread = 0.2;
  fire.label = "fire";
  Emitter puff;
  puff.kind = EmitterKind::kBox;
  puff.box = {{-0.3, -0.3, 0.2}, {0.3, 0.3, 0.4}};
  puff.rate = 5000, puff.lifetime = 0.7, puff.temperature = 600, puff.stop = 0.5;
  puff.label = "puff";
  s.emitters = {fire, puff};
  return s;
}

using test::expect_same_bits;

void expect_same_bits(const FireSystem& a, const FireSystem& b, const std::string& what) {
  const ParticleSet& p = a.particles();
  const ParticleSet& q = b.particles();
  ASSERT_EQ(p.id, q.id) << what;
  for (const auto member : {&ParticleSet::x, &ParticleSet::y, &ParticleSet::z, &ParticleSet::vx, &ParticleSet::vy,
                            &ParticleSet::vz, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
    expect_same_bits(p.*member, q.*member, what + ": a particle array");
  expect_same_bits(a.temperature(), b.temperature(), what + ": temperature");
  expect_same_bits(a.age(), b.age(), what + ": age");
  EXPECT_EQ(a.stats().emitted, b.stats().emitted) << what;
}

TEST(FireBodies, AStepBackendEndsACampfireInTheCpuStepsBits) {
  FireSystem cpu(campfire());
  FireSystem dev = cpu;
  auto backend = std::make_shared<gpu::HostFireBackend>();
  dev.set_step_backend(backend);
  std::size_t most = 0;
  for (std::uint64_t chunk : {1u, 15u, 17u, 150u, 1u, 66u}) {
    cpu.advance(chunk);
    dev.advance(chunk);
    expect_same_bits(cpu, dev, "at step " + std::to_string(cpu.step_count()));
    most = std::max(most, cpu.particles().size());
  }
  EXPECT_EQ(dev.step_count(), 250u);
  EXPECT_EQ(dev.time(), cpu.time());
  EXPECT_EQ(backend->uploads, 6);
  EXPECT_EQ(backend->moves, 250);
  EXPECT_EQ(backend->sorts, 15);  // every 16 steps
  // Particles died of age and left the domain: fewer alive than were born, the puff gone.
  const FireStats st = cpu.stats();
  EXPECT_GT(most, 2000u);
  EXPECT_LT(st.alive + 1000, st.emitted);
  dev.set_step_backend(nullptr);  // back on the CPU's loops: the same run goes on
  cpu.advance(20), dev.advance(20);
  expect_same_bits(cpu, dev, "after the backend");
}

TEST(FireBodies, ABackendRunStopsWithTheCpusMessage) {
  FireSettings s = campfire();
  s.emitters[1].temperature = 1e308;  // its buoyancy overflows: the puff's first particles are not finite
  FireSystem cpu(s);
  FireSystem dev = cpu;
  dev.set_step_backend(std::make_shared<gpu::HostFireBackend>());
  const std::string a = test::error_message([&] { cpu.advance(10); });
  const std::string b = test::error_message([&] { dev.advance(10); });
  EXPECT_NE(a.find("is not finite"), std::string::npos) << "[" << a << "]";
  EXPECT_EQ(b, a);
}

}  // namespace
}  // namespace cascade::models
