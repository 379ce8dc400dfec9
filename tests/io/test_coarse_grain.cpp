// Coarse-grained fields: a lattice moving as one gives, inside, the density m / a³, its
// velocity and no kinetic stress, and the fields hold the whole mass; one contact's stress
// integrates to l ⊗ f.
#include <gtest/gtest.h>

#include <cmath>

#include "cascade/core/error.hpp"
#include "cascade/io/coarse_grain.hpp"

namespace cascade {
namespace {

Material glass() {
  Material m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = 5e7;
  m.poisson_ratio = 0.25;
  return m;
}

TEST(CoarseGrain, ALatticeMovingAsOneHasItsDensityAndVelocity) {
  const double a = 0.002, r = 0.0009;
  DemSystem::State st;
  std::uint32_t id = 0;
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) st.particles.add(id++, r, glass(), 0, {a * (i + 0.5), a * (j + 0.5), a * (k + 0.5)}, {1, 0, 0}, {});
  const double m = 1.0 / st.particles.inv_mass[0];
  const Box box{{-0.01, -0.01, -0.01}, {0.042, 0.042, 0.042}};
  const CoarseGrainedFields f = coarse_grain(st, {}, box, {0.002, 0.002});
  double mass = 0;
  for (double rho : f.density) mass += rho * f.spacing * f.spacing * f.spacing;
  EXPECT_NEAR(mass, m * 4096, 1e-3 * m * 4096) << "the fields hold the whole mass";
  // The centre of the lattice, more than 3 w from its faces.
  const std::size_t c = 10 + f.dims[0] * (10 + f.dims[1] * 10);  // (0.01, 0.01, 0.01) + origin offset
  const double x = f.origin[0] + f.spacing * 10;
  ASSERT_NEAR(x, 0.01, 1e-12);
  EXPECT_NEAR(f.density[c], m / (a * a * a), 0.01 * m / (a * a * a));
  EXPECT_NEAR(f.velocity[3 * c], 1.0, 1e-12);
  EXPECT_NEAR(f.velocity[3 * c + 1], 0.0, 1e-12);
  for (int q = 0; q < 9; ++q) EXPECT_NEAR(f.kinetic_stress[9 * c + q], 0.0, 1e-9 * f.density[c]);
}

TEST(CoarseGrain, AContactsStressIntegratesToItsBranchTimesItsForce) {
  DemSystem::State st;
  st.particles.add(0, 0.001, glass(), 0, {0.0, 0.0, 0.0}, {}, {});
  st.particles.add(1, 0.001, glass(), 0, {0.0019, 0.0, 0.0}, {}, {});
  ContactRecord c;
  c.id = 0, c.partner = 1;
  c.point = {0.00095, 0, 0}, c.normal = {1, 0, 0};
  c.normal_force = {-2.0, 0, 0}, c.tangential_force = {0, 0.5, 0};  // on particle 0: pushed back, dragged along y
  const CoarseGrainedFields f = coarse_grain(st, {c}, {{-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}}, {0.0005, 0.001});
  double xx = 0, xy = 0, yy = 0;
  const double cell3 = f.spacing * f.spacing * f.spacing;
  for (std::size_t k = 0; k < f.density.size(); ++k)
    xx += f.contact_stress[9 * k] * cell3, xy += f.contact_stress[9 * k + 1] * cell3, yy += f.contact_stress[9 * k + 4] * cell3;
  EXPECT_NEAR(xx, 0.0019 * -2.0, 1e-3 * 0.0038);  // l_x f_x: compression negative
  EXPECT_NEAR(xy, 0.0019 * 0.5, 1e-3 * 0.00095);
  EXPECT_NEAR(yy, 0.0, 1e-12);
  EXPECT_THROW((void)coarse_grain(st, {}, {{0, 0, 0}, {1, 1, 1}}, {1e-4, 0}), Error);
}

}  // namespace
}  // namespace cascade
