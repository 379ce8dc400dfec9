// The sphere DEM step's bodies (dem/dem_bodies.hpp) on the host, through a step backend that
// holds its own copy of every array as a device does and runs the bodies through host_launch
// (backwards): a dense pile stepped on it ends in the CPU step's bits, through rebuilds, uploads
// and downloads, and stops with the CPU's message naming the same particle. The CUDA backend
// (test_device_dem.cpp) is checked the same way on a device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/host_launch.hpp"
#include "cascade/dem/step_backend.hpp"
#include "dem_pile.hpp"

namespace cascade {
namespace {

using test::PileKind;

class HostBackend final : public StepBackend {
 public:
  [[nodiscard]] const char* name() const override { return "host (the bodies through host_launch)"; }

  void upload(const dem::StepView& view) override {
    dev_ = view;
    std::size_t q = 0;
    dem::for_each_array(view, dev_, [&](auto* from, auto*& to, std::size_t count, bool) {
      using T = std::remove_cv_t<std::remove_pointer_t<decltype(from)>>;
      if (q == buffers_.size()) buffers_.emplace_back();
      std::vector<double>& b = buffers_[q++];
      b.assign((count * sizeof(T) + sizeof(double) - 1) / sizeof(double) + 1, -1.0);  // stale values would show
      if (count > 0) std::memcpy(b.data(), from, count * sizeof(T));
      to = reinterpret_cast<T*>(b.data());
    });
    entry_.assign(12 * std::size_t{view.entries} + 1, -1.0);
    dev_.entry = entry_.data();
    ++uploads;
  }

  void download(const dem::StepView& view) override {
    dem::for_each_array(view, dev_, [&](auto* to, auto* from, std::size_t count, bool changes) {
      using T = std::remove_pointer_t<decltype(to)>;
      if constexpr (!std::is_const_v<T>)
        if (changes && count > 0) std::memcpy(to, from, count * sizeof(T));
    });
  }

  KickResult kick(bool second_half, bool first_half, bool wrap, const dem::KickConstants& k) override {
    ++kicks;
    if (second_half && first_half) return wrap ? run_kick<true, true, true>(k) : run_kick<true, true, false>(k);
    if (second_half) return wrap ? run_kick<true, false, true>(k) : run_kick<true, false, false>(k);
    return wrap ? run_kick<false, true, true>(k) : run_kick<false, true, false>(k);
  }

  void forces() override {
    ++force_passes;
    gpu::host_launch(dev_.entries, [&](std::size_t k) { dem::pair_entry<false>(k, dev_); });
    gpu::host_launch(dev_.n, [&](std::size_t i) { dem::particle_sums<false>(i, dev_); });
  }

  int uploads = 0, kicks = 0, force_passes = 0;

 private:
  template <bool kSecond, bool kFirst, bool kWrap>
  KickResult run_kick(const dem::KickConstants& k) {
    KickResult r{dev_.n, dev_.n, 0.0};
    gpu::host_launch(dev_.n, [&](std::size_t i) {
      const dem::KickOutcome o = dem::kick_particle<kSecond, kFirst, kWrap>(i, dev_.p, k);
      if (o.stop) r.blown = std::min(r.blown, i);
      if (o.outside) r.outside = std::min(r.outside, i);
      r.max_move2 = std::max(r.max_move2, o.move2);
    });
    return r;
  }

  dem::StepView dev_{};
  std::vector<std::vector<double>> buffers_;
  std::vector<double> entry_;
};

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
    auto backend = std::make_shared<HostBackend>();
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
    EXPECT_GT(cpu.rebuilds(), 2u) << test::pile_name(kind);  // springs carried through rebuilds on the host
    EXPECT_GT(cpu.stats().contacts, 50u) << test::pile_name(kind);  // a dense pile: the laws did the work
    EXPECT_EQ(dev.stats().contacts, cpu.stats().contacts);
    EXPECT_EQ(backend->kicks, 3000 + 6);
    EXPECT_EQ(backend->force_passes, 3000);
    EXPECT_EQ(backend->uploads, 6 + static_cast<int>(dev.rebuilds() - rebuilds_before));  // a call's, a rebuild's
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
    dev.set_step_backend(std::make_shared<HostBackend>());
    std::string cpu_message, dev_message;
    try {
      cpu.advance(2000);
    } catch (const Error& e) {
      cpu_message = e.what();
    }
    try {
      dev.advance(2000);
    } catch (const Error& e) {
      dev_message = e.what();
    }
    EXPECT_NE(cpu_message.find(blow_up ? "blew up" : "particle 740 left the domain"), std::string::npos) << "[" << cpu_message << "]";
    EXPECT_EQ(dev_message, cpu_message);
    expect_same_bits(cpu.state().particles, dev.state().particles, "at the error");
  }
}

TEST(DemBodies, ABackendIsRefusedWhereItCannotKeepTheCpusResults) {
  DemSystem sys = test::dense_pile(PileKind::kWalled);
  DemSettings s = sys.settings();
  s.energy_ledger = true;
  DemSystem ledger(s, sys.state().particles);
  try {
    ledger.set_step_backend(std::make_shared<HostBackend>());
    FAIL() << "the energy ledger with a backend was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("energy ledger"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ledger.step_backend(), nullptr);
}

}  // namespace
}  // namespace cascade
