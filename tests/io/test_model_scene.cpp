// Scenes of the particle models ([model] kind = "sph" | "spring-mass") and [[probes]].
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/io/scene.hpp"

namespace cascade {
namespace {

const std::string kSph = R"([model]
kind = "sph"
spacing = 0.01
viscosity = 0.05

[simulation]
dt = 1e-4
steps = 20
gravity = [0, 0, -9.81]

[domain]
min = [0, 0, 0]
max = [0.2, 0.1, 0.2]

[[fluid]]
min = [0, 0, 0]
max = [0.05, 0.1, 0.1]

[[walls]]
type = "box"
min = [0, 0, 0]
max = [0.2, 0.1, 0.2]

[[probes]]
name = "front"
kind = "max"
axis = "x"
)";

const std::string kSpring = R"([model]
kind = "spring-mass"
radius = 0.01
spring = 8000
damping = 0.5
bond_stiffness = 2000

[simulation]
dt = 5e-5
duration = 0.01

[domain]
min = [0, 0, 0]
max = [1, 1, 1]

[[fluid]]
min = [0, 0, 0]
max = [0.1, 0.1, 0.04]

[[soft_bodies]]
min = [0.5, 0.5, 0.5]
max = [0.56, 0.54, 0.52]
velocity = [1, 0, 0]
)";

std::string error_of(const std::string& text) {
  try {
    (void)parse_scene(text, "m.toml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::string& text, const std::string& wanted) {
  const std::string e = error_of(text);
  EXPECT_NE(e.find(wanted), std::string::npos) << "wanted '" << wanted << "' in: " << e;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ModelScene, LoadsAnSphScene) {
  const Scene s = parse_scene(kSph, "m.toml");
  ASSERT_EQ(s.model.kind, ModelKind::kSph);
  EXPECT_EQ(s.model.particles.size(), 5u * 10u * 10u);  // the block filled at the spacing
  EXPECT_DOUBLE_EQ(s.model.particles.x[0], 0.005);
  EXPECT_DOUBLE_EQ(s.model.sph.spacing, 0.01);
  EXPECT_DOUBLE_EQ(s.model.sph.viscosity, 0.05);
  EXPECT_EQ(s.model.sph.walls.size(), 6u);
  EXPECT_EQ(s.steps, 20u);
  ASSERT_EQ(s.probes.size(), 1u);
  EXPECT_EQ(s.probes[0].name, "front");
  EXPECT_EQ(s.probes[0].axis, 0);
}

TEST(ModelScene, LoadsASpringMassSceneWithASoftBody) {
  const Scene s = parse_scene(kSpring, "m.toml");
  ASSERT_EQ(s.model.kind, ModelKind::kSpringMass);
  // Water 5 x 5 x 2 at spacing 2 r, the body 3 x 2 x 1.
  ASSERT_EQ(s.model.particles.size(), 50u + 6u);
  EXPECT_EQ(s.steps, 200u);
  EXPECT_DOUBLE_EQ(s.model.particles.vx[55], 1.0);
  EXPECT_DOUBLE_EQ(s.model.particles.vx[0], 0.0);
  // A 3 x 2 x 1 lattice: 7 edges along the axes and 4 face diagonals.
  EXPECT_EQ(s.model.bonds.size(), 11u);
  for (const models::Bond& b : s.model.bonds) {
    EXPECT_GE(b.a, 50u);
    EXPECT_GE(b.b, 50u);
  }
}

TEST(ModelScene, ErrorsNameFileLineAndKey) {
  expect_error(replaced(kSph, "viscosity = 0.05", "viscosity = 0.05\ncolour = 2"), "m.toml:5: [model]: unknown key 'colour'");
  expect_error(replaced(kSph, "spacing = 0.01\n", ""), "[model]: missing key 'spacing'");
  expect_error(replaced(kSph, "spacing = 0.01", "spacing = -0.01"), "m.toml:3: [model]: key 'spacing' must be positive");
  expect_error(replaced(kSph, "kind = \"sph\"", "kind = \"sph\"\nsolver = \"dfsph\""), "solver must be \"wcsph\"");
  expect_error(replaced(kSph, "kind = \"sph\"", "kind = \"sph\"\nsolver = \"iisph\"\nrelaxation = 2"), "relaxation must lie in (0, 1]");
  EXPECT_EQ(parse_scene(replaced(kSph, "kind = \"sph\"", "kind = \"sph\"\nsolver = \"iisph\""), "m.toml").model.sph.solver,
            models::SphSettings::Solver::kIisph);
  expect_error(replaced(kSph, "max = [0.05, 0.1, 0.1]", "max = [0.05, 0.1, 0.3]"), "m.toml:15: [[fluid]]: the block reaches outside the domain");
  expect_error(kSph + "[[fluid]]\nmin = [0.01, 0, 0]\nmax = [0.02, 0.1, 0.05]\n", "the block overlaps the block at line 15");
  // A vortex lattice too fine to count in an integer: named, no overflow.
  {
    std::ifstream in(std::string(CASCADE_SCENES) + "/vortex-ring.toml");
    const std::string ring((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_FALSE(ring.empty());
    expect_error(ring + "\n[[lattices]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\nspacing = 1e-300\n",
                 "[[lattices]]: more than 10^8 vortons");
  }
  // A block whose particle count does not fit an integer (the fuzzer's find): named, no overflow.
  expect_error(replaced(kSph, "spacing = 0.01", "spacing = 1e-300"), "m.toml:15: [[fluid]]: more than 2e9 particles");
  expect_error(kSph + "[[soft_bodies]]\nmin = [0.1, 0, 0]\nmax = [0.12, 0.1, 0.05]\n", "[[soft_bodies]] need [model] kind = \"spring-mass\"");
  expect_error(kSph + "[[materials]]\nname = \"x\"\n", "scene: unknown key 'materials'");
  expect_error(kSph + "[[walls]]\ntype = \"plane\"\npoint = [0, 0, 0.05]\nnormal = [0, 0, 1]\n",
               "[[fluid]]: the block reaches behind the wall at line");
  expect_error(replaced(kSph, "axis = \"x\"", "axis = \"w\""), "m.toml:27: [[probes]]: axis must be \"x\", \"y\" or \"z\"");
  expect_error(replaced(kSph, "axis = \"x\"\n", ""), "a max probe needs 'axis'");
  expect_error(replaced(kSph, "kind = \"max\"", "kind = \"median\""), "kind must be \"max\", \"min\", \"centroid\", \"count\" or \"energy\"");
  expect_error(replaced(kSph, "name = \"front\"", "name = \"front,x\""), "letters, digits");
  expect_error(kSph + "[[probes]]\nname = \"front\"\nkind = \"count\"\n", "probe 'front' is defined twice");
  expect_error(replaced(kSpring, "spring = 8000", "spring = 0"), "key 'spring' must be positive");
  expect_error(replaced(kSpring, "damping = 0.5", "damping = -1"), "key 'damping' must be >= 0");
  expect_error(replaced(kSpring, "kind = \"spring-mass\"", "kind = \"springs\""), "kind must be \"dem\", \"sph\", \"spring-mass\", \"vortex\" or \"fire\"");
}

const std::string kFire = R"([model]
kind = "fire"
cooling = 2
wind = [1, 0, 0]

[simulation]
dt = 1e-3
steps = 10
gravity = [0, 0, -9.81]

[domain]
min = [-1, -1, 0]
max = [1, 1, 3]

[[emitters]]
kind = "box"
min = [-0.1, -0.1, 0]
max = [0.1, 0.1, 0.1]
rate = 1000
lifetime = 1
temperature = 1400
)";

TEST(ModelScene, LoadsAFireSceneAndItsErrors) {
  const Scene s = parse_scene(kFire, "m.toml");
  ASSERT_EQ(s.model.kind, ModelKind::kFire);
  ASSERT_EQ(s.model.fire.emitters.size(), 1u);
  EXPECT_EQ(s.model.fire.emitters[0].kind, models::EmitterKind::kBox);
  EXPECT_DOUBLE_EQ(s.model.fire.emitters[0].rate, 1000);
  EXPECT_DOUBLE_EQ(s.model.fire.wind[0], 1);
  EXPECT_EQ(s.model.particles.size(), 0u);
  expect_error(replaced(kFire, "kind = \"box\"", "kind = \"cone\""), "kind must be \"point\", \"disc\", \"box\" or \"surface\"");
  expect_error(replaced(kFire, "lifetime = 1", "lifetime = 0"), "m.toml:20: [[emitters]]: key 'lifetime' must be positive");
  expect_error(replaced(kFire, "rate = 1000\n", ""), "[[emitters]]: missing key 'rate'");
  expect_error(replaced(kFire, "kind = \"box\"", "kind = \"surface\"\nfile = \"missing.stl\""), "missing.stl");
  expect_error(replaced(kFire, "cooling = 2", "cooling = 2\nspacing = 1"), "[model]: unknown key 'spacing'");
}

TEST(ModelScene, DemScenesTakeProbesToo) {
  const std::string dem = R"([simulation]
dt = 1e-6
steps = 10
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
[[particles]]
material = "glass"
radius = 0.01
position = [0.5, 0.5, 0.5]
[[probes]]
name = "top"
kind = "centroid"
region_min = [0, 0, 0.4]
region_max = [1, 1, 1]
)";
  const Scene s = parse_scene(dem, "d.toml");
  ASSERT_EQ(s.probes.size(), 1u);
  EXPECT_EQ(s.probes[0].kind, models::ProbeKind::kCentroid);
  ASSERT_TRUE(s.probes[0].region.has_value());
  EXPECT_EQ(s.probes[0].region->min[2], 0.4);
}

}  // namespace
}  // namespace cascade
