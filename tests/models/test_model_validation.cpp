// Long validations of the particle models (release build only): the SPH hydrostatic tank and
// the dam break of Koshizuka & Oka (1996) run through `cascade run`.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "models/model_scenes.hpp"

namespace cascade::models {
namespace {

// Water at rest in an infinite tank (periodic in x and y, floor at z = 0), gravity ramped up
// over 0.5 s (Adami et al. 2012); a pressure gauge (the kernel average of the particles'
// pressures) read every step from 1.0 to 1.5 s gives ρ g (H - z) within 3 % between 0.2 H and
// 0.8 H (single particles carry the weakly compressible scheme's acoustic noise).
// The tank (below), for either solver; IISPH runs at four times the weakly compressible dt.
// max_speed: what is left of the settling. The implicit solver's residual motion is set by its
// tolerance (measured on this tank at 4x the step: 0.2 m/s at the defaults 1e-3 / 1e-2, 0.07 m/s
// at 1e-4 / 1e-3, 0.02 m/s at 1e-5 / 1e-4 with 47 sweeps a step); sqrt(g H) = 1.4 m/s.
void hydrostatic(SphSettings::Solver solver, double dt_factor, double max_speed);

TEST(SphValidation, HydrostaticPressureMatchesRhoGDepth) { hydrostatic(SphSettings::Solver::kWeaklyCompressible, 1, 0.02); }
TEST(SphValidation, IisphHydrostaticPressureMatchesRhoGDepthAtFourTimesTheStep) {
  hydrostatic(SphSettings::Solver::kIisph, 4, 0.1);
}

void hydrostatic(SphSettings::Solver solver, double dt_factor, double max_speed) {
  const double dx = 0.01, H = 0.2;
  SphSettings s;
  s.spacing = dx;
  s.gravity = {0, 0, -9.81};
  s.domain.box = {{0, 0, -0.05}, {8 * dx, 8 * dx, 0.4}};
  s.domain.periodic = {true, true, false};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  s.viscosity = 0.1;
  s.gravity_ramp = 0.5;
  s.dt = 1e-3;
  s.allow_large_dt = true;
  ParticleSet p;
  test::fill_block(p, {0, 0, 0}, {8 * dx, 8 * dx, H}, dx);
  s.dt = dt_factor * 0.25 * SphSystem(s, p).critical_time_step();
  s.solver = solver;
  s.density_tolerance = 1e-4;
  s.max_density_tolerance = 1e-3;
  s.allow_large_dt = false;
  SphSystem sys(s, p);
  // The surface height of the particles' volume at rest density.
  const double surface = double(sys.particles().size()) * sys.mass() / (1000.0 * 8 * dx * 8 * dx);
  std::vector<double> z, sum;
  for (double d = 0.2 * H; d <= 0.8 * H + 1e-12; d += 0.02 * H) z.push_back(d), sum.push_back(0);
  int samples = 0;
  while (sys.time() < 1.5) {
    sys.step();
    if (sys.time() < 1.0) continue;
    for (std::size_t k = 0; k < z.size(); ++k) sum[k] += sys.pressure_at({4 * dx, 4 * dx, z[k]});
    ++samples;
  }
  for (std::size_t k = 0; k < z.size(); ++k) {
    const double expected = 1000.0 * 9.81 * (surface - z[k]);
    EXPECT_NEAR(sum[k] / samples, expected, 0.03 * expected) << "z = " << z[k];
  }
  EXPECT_LT(sys.stats().max_speed, max_speed);
}

// scenes/sph-dam-break.toml through the command line: the probe `front` in stats.csv against
// the measured surge front, Z/L within 10 % for T = t sqrt(2g/L) <= 3.
TEST(SphValidation, DamBreakFrontFollowsKoshizukaAndOka) {
  const std::string out = std::string(CASCADE_BUILD_DIR) + "/validation_dam_break";
  const std::string cmd = std::string(CASCADE_BINARY) + " run " + CASCADE_SCENES + "/sph-dam-break.toml --out " + out +
                          " > " + out + ".log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << out << ".log";
  std::ifstream in(out + "/stats.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) header.push_back(c);
  }
  const auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return std::size_t{0};
  };
  const std::size_t t_col = column("time"), front_col = column("front");
  const double L = 0.146, scale = std::sqrt(2 * 9.81 / L);
  std::vector<double> T, Z;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) v.push_back(std::stod(c));
    T.push_back(v[t_col] * scale);
    Z.push_back(v[front_col] / L);
  }
  const double data[7][2] = {{0.381, 1.111}, {0.769, 1.252}, {1.153, 1.505}, {1.537, 1.892},
                             {1.935, 2.241}, {2.323, 2.615}, {2.719, 3.003}};
  for (const auto& [t, z] : data) {
    std::size_t k = 0;
    while (k + 2 < T.size() && T[k + 1] < t) ++k;
    ASSERT_LE(T[k], t);
    ASSERT_GE(T[k + 1], t);
    const double front = Z[k] + (Z[k + 1] - Z[k]) * (t - T[k]) / (T[k + 1] - T[k]);
    EXPECT_NEAR(front, z, 0.1 * z) << "T = " << t;
  }
}

}  // namespace
}  // namespace cascade::models
