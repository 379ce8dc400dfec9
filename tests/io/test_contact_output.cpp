// Output for analysis: a stack of five beads resting on a floor, where every contact force is
// the weight above it — the contact records, the Love–Weber stress of each bead
// (σ_zz V = −R m g (2 k_above + 1)) and its coordination number — and the contact files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <unistd.h>

#include "cascade/io/contact_output.hpp"

namespace cascade {
namespace {

Material glass() {
  Material m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = 5e7;
  m.poisson_ratio = 0.25;
  m.restitution = 0.3;
  m.friction = 0.5;
  return m;
}

TEST(ContactOutput, AStackCarriesItsWeightDownAndTheStressShowsIt) {
  const Material m = glass();
  DemSettings s;
  s.dt = 1e-5;
  s.gravity = {0, 0, -9.81};
  s.materials = {m};
  s.domain = {{-0.01, -0.01, 0}, {0.01, 0.01, 0.02}};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  const double r = 0.001;
  Particles p;
  for (std::uint32_t k = 0; k < 5; ++k) p.add(k, r, m, 0, {0, 0, r + 2 * r * k}, {}, {});
  DemSystem sys(s, p);
  for (int step = 0; step < 20000; ++step) sys.step();
  const std::vector<ContactRecord> contacts = sys.contact_records();
  ASSERT_EQ(contacts.size(), 5u) << "four between beads, one with the floor";
  const double mass = 1.0 / sys.state().particles.inv_mass[0], weight = mass * 9.81;
  for (const ContactRecord& c : contacts) {
    // The contact below bead k carries the five beads from k up.
    const std::uint32_t k = c.kind == ContactRecord::Partner::kPlane ? 0 : c.partner;
    const double carried = double(5 - k) * weight;
    EXPECT_NEAR(std::abs(c.normal_force[2]), carried, 1e-3 * carried) << "contact below bead " << k;
    EXPECT_LT(std::abs(c.tangential_force[2]), 1e-9 * weight);
  }
  const DemSystem::State state = sys.state();
  const ContactFields f = contact_fields(state, contacts);
  const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  for (std::size_t k = 0; k < 5; ++k) {
    const double above = double(4 - k);
    const double expected = -r * weight * (2 * above + 1) / volume;
    EXPECT_NEAR(f.stress[k][8], expected, 2e-3 * std::abs(expected)) << "bead " << k;
    EXPECT_NEAR(f.stress[k][0], 0.0, 1e-9 * std::abs(expected));
    EXPECT_EQ(f.coordination[k], k == 4 ? 1u : 2u);
  }

  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("cascade_contacts_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string name = write_contacts(dir.string(), state, contacts);
  EXPECT_TRUE(std::filesystem::exists(dir / name));
  std::ifstream csv(dir / (name.substr(0, name.size() - 4) + ".csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "id,partner_kind,partner,x,y,z,nx,ny,nz,normal_force,ftx,fty,ftz,overlap");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 5);
  std::filesystem::remove_all(dir);
}

TEST(ContactOutput, APairAcrossAPeriodicFaceTakesItsLeversAtTheNearestImage) {
  // Two beads pressed together across the periodic face x = 0 = 10 mm, no gravity: each bead's
  // stress is −(lever · |f|) / V along x, with the lever R − δ/2 (not the domain's length).
  const Material m = glass();
  DemSettings s;
  s.dt = 1e-6;
  s.materials = {m};
  s.domain = {{0, -0.01, -0.01}, {0.01, 0.01, 0.01}};
  s.periodic = {true, false, false};
  const double r = 0.001;
  Particles p;
  p.add(0, r, m, 0, {0.01 - 0.95 * r, 0, 0}, {}, {});
  p.add(1, r, m, 0, {0.95 * r, 0, 0}, {}, {});
  DemSystem sys(s, p);
  sys.step();
  const std::vector<ContactRecord> contacts = sys.contact_records();
  ASSERT_EQ(contacts.size(), 1u);
  const ContactRecord& c = contacts[0];
  const double f = std::abs(c.normal_force[0]), lever = r - 0.5 * c.overlap;
  ASSERT_GT(f, 0.0);
  const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r, expected = -lever * f / volume;
  const ContactFields fields = contact_fields(sys.state(), contacts, PeriodicAxes::of(s));
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(fields.stress[k][0], expected, 1e-9 * std::abs(expected)) << "bead " << k;
    EXPECT_EQ(fields.coordination[k], 1u);
  }
  const ContactFields unwrapped = contact_fields(sys.state(), contacts);
  EXPECT_GT(std::abs(unwrapped.stress[1][0]), 3 * std::abs(expected)) << "the check would not check";
}

}  // namespace
}  // namespace cascade
