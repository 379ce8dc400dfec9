// The sphere DEM step's bodies (dem/dem_bodies.hpp) on the host, through the emulated device
// backend (gpu/host_emulation.hpp: its own copy of every array, the bodies through host_launch,
// backwards): a dense pile stepped on it ends in the CPU step's bits, through rebuilds, uploads
// and downloads, and stops with the CPU's message naming the same particle. The CUDA backend
// (test_device_dem.cpp) is checked the same way on a device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/gpu/host_emulation.hpp"
#include "support/error_message.hpp"
#include "support/dem_pile.hpp"

namespace cascade {
namespace {

using test::PileKind;

void expect_same_bits(const Particles& a, const Particles& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  const AlignedVector<double> Particles::*arrays[] = {&Particles::x,  &Particles::y,  &Particles::z,  &Particles::vx,
                                                      &Particles::vy, &Particles::vz, &Particles::wx, &Particles::wy,
                                                      &Particles::wz, &Particles::fx, &Particles::fy, &Particles::tz};
  for (const auto member : arrays)
    for (std::size_t i = 0; i < a.size(); ++i)
      ASSERT_EQ(std::memcmp(&(a.*member)[i], &(b.*member)[i], sizeof(double)), 0)
          << what << ": particle id " << a.id[i] << " differs: " << (a.*member)[i] << " against " << (b.*member)[i];
}

TEST(DemBodies, AStepBackendEndsADensePileInTheCpuStepsBits) {
  for (PileKind kind : {PileKind::kWalled, PileKind::kPeriodic, PileKind::kLinear, PileKind::kWet, PileKind::kSticky}) {
    DemSystem cpu = test::dense_pile(kind);
    DemSystem dev = cpu;
    auto backend = std::make_shared<gpu::HostDemBackend>();
    dev.set_step_backend(backend);
    const std::uint64_t rebuilds_before = dev.rebuilds();
    ASSERT_EQ(dev.step_backend(), backend.get());
    // Calls of several lengths: uploads and downloads between them; one step alone too.
    std::uint64_t done = 0;
    for (std::uint64_t chunk : {1u, 7u, 500u, 1u, 1491u, 1000u}) {
      cpu.advance(chunk);
      dev.advance(chunk);
      done += chunk;
      expect_same_bits(cpu.state().particles, dev.state().particles,
                       std::string(test::pile_name(kind)) + " after " + std::to_string(done) + " steps");
    }
    EXPECT_EQ(dev.step_count(), 3000u);
    EXPECT_EQ(dev.time(), cpu.time());
    EXPECT_EQ(dev.rebuilds(), cpu.rebuilds());
    EXPECT_GT(cpu.rebuilds(), 2u) << test::pile_name(kind);  // springs carried through the rebuilds
    EXPECT_GT(cpu.stats().contacts, 50u) << test::pile_name(kind);  // a dense pile: the laws did the work
    EXPECT_EQ(dev.stats().contacts, cpu.stats().contacts);
    EXPECT_EQ(backend->kicks, 3000 + 6);
    EXPECT_EQ(backend->force_passes, 3000);
    // One upload a call: the lists were rebuilt on the backend (sort, pairs, reverse rows, springs
    // carried by key, wall candidates), the host taking them at the end of each call.
    EXPECT_EQ(backend->uploads, 6);
    EXPECT_EQ(backend->rebuilds, static_cast<int>(dev.rebuilds() - rebuilds_before));
    // The springs are the CPU's too: the contact records hold their forces.
    const auto a = cpu.contact_records(), b = dev.contact_records();
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t c = 0; c < a.size(); ++c) EXPECT_EQ(a[c].tangential_force, b[c].tangential_force) << c;
    dev.set_step_backend(nullptr);  // back on the CPU's loops: the same run goes on
    cpu.advance(100), dev.advance(100);
    expect_same_bits(cpu.state().particles, dev.state().particles, "after the backend");
  }
}

TEST(DemBodies, ABackendRunStopsWithTheCpusMessageNamingTheParticle) {
  for (bool blow_up : {true, false}) {
    DemSystem cpu = test::dense_pile(PileKind::kWalled);
    // Particle 740 (in the top layer) put almost onto particle 741 (they blow up), or sent
    // upwards fast enough to leave the box.
    const std::uint32_t id = 740;
    if (blow_up) {
      const Particles& p = cpu.particles();
      const std::size_t at = static_cast<std::size_t>(std::find(p.id.begin(), p.id.end(), 741u) - p.id.begin());
      const double x[3] = {p.x[at] + 1e-5, p.y[at], p.z[at]};
      cpu.set_positions({&id, 1}, {x, 3});
      DemSettings s = cpu.settings();
      s.max_speed = 3.0;  // the pair flies apart faster than this
      cpu = DemSystem(s, cpu.state().particles);
    } else {
      const double v[3] = {0.0, 0.0, 60.0};
      cpu.set_velocities({&id, 1}, {v, 3});
    }
    DemSystem dev = cpu;
    dev.set_step_backend(std::make_shared<gpu::HostDemBackend>());
    const std::string cpu_message = test::error_message([&] { cpu.advance(2000); });
    const std::string dev_message = test::error_message([&] { dev.advance(2000); });
    EXPECT_NE(cpu_message.find(blow_up ? "blew up" : "particle 740 left the domain"), std::string::npos) << "[" << cpu_message << "]";
    EXPECT_EQ(dev_message, cpu_message);
    expect_same_bits(cpu.state().particles, dev.state().particles, "at the error");
  }
}

TEST(DemBodies, ABackendKeepsTheEnergyLedgerInTheCpusBits) {
  // The ledger's per-particle dissipation comes back every step and is summed on the host in
  // slot order: the same total, bit for bit, for every kind of pile.
  for (PileKind kind : {PileKind::kWalled, PileKind::kPeriodic, PileKind::kLinear, PileKind::kWet, PileKind::kSticky}) {
    const DemSystem pile = test::dense_pile(kind);
    DemSettings s = pile.settings();
    s.energy_ledger = true;
    DemSystem cpu(s, pile.state().particles);
    DemSystem dev = cpu;
    dev.set_step_backend(std::make_shared<gpu::HostDemBackend>());
    for (std::uint64_t chunk : {1u, 700u, 800u}) cpu.advance(chunk), dev.advance(chunk);
    const double a = cpu.stats().dissipated, b = dev.stats().dissipated;
    EXPECT_GT(a, 0.0) << test::pile_name(kind);
    EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << test::pile_name(kind) << ": " << a << " against " << b;
    expect_same_bits(cpu.state().particles, dev.state().particles, test::pile_name(kind));
  }
}

}  // namespace
}  // namespace cascade
