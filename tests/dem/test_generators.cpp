// The scene builder's generators (dem/generators.hpp) without a scene file: lattice counts and
// positions, random packings without overlap, refusals naming their setting, and the
// benchmark's scene built with them equal, particle for particle, to its TOML text parsed.
#include <gtest/gtest.h>

#include <cmath>

#include "cascade/dem/generators.hpp"
#include "cascade/io/scene.hpp"
#include "dem_bench.hpp"

namespace cascade {
namespace {

TEST(Generators, ALatticeFillsItsBox) {
  Random rng(1);
  const GeneratedSpheres g = generate_lattice({{{0, 0, 0}, {1.0, 0.5, 0.25}}, 0.1, {0.05, 0.05, false, {}}}, rng);
  ASSERT_EQ(g.centre.size(), 10u * 5u * 2u);  // (room / spacing) + 1 per axis
  EXPECT_DOUBLE_EQ(g.centre[0][0], 0.05);
  EXPECT_DOUBLE_EQ(g.centre.back()[0], 0.95);
  EXPECT_DOUBLE_EQ(g.centre.back()[2], 0.15);
  try {
    (void)generate_lattice({{{0, 0, 0}, {1, 1, 1}}, 0.05, {0.03, 0.03, false, {}}}, rng);
    FAIL();
  } catch (const GenerateError& e) {
    EXPECT_EQ(e.key(), "spacing");
  }
}

TEST(Generators, ARandomPackingNeverOverlapsItselfOrWhatIsThere) {
  Random rng(7);
  const std::vector<double> x{0.5}, y{0.5}, z{0.5}, r{0.2};
  const GeneratedSpheres g = generate_random_packing({{{0, 0, 0}, {1, 1, 1}}, 300, {0.02, 0.04, true, {}}, {}, false, {}}, rng, {x, y, z, r});
  ASSERT_EQ(g.centre.size(), 300u);
  for (std::size_t a = 0; a < g.centre.size(); ++a) {
    EXPECT_GE(g.radius[a], 0.02);
    EXPECT_LE(g.radius[a], 0.04);
    const double d0 = std::hypot(g.centre[a][0] - 0.5, g.centre[a][1] - 0.5, g.centre[a][2] - 0.5);
    EXPECT_GE(d0, 0.2 + g.radius[a]);
    for (std::size_t b = 0; b < a; ++b) {
      const double d = std::hypot(g.centre[a][0] - g.centre[b][0], g.centre[a][1] - g.centre[b][1], g.centre[a][2] - g.centre[b][2]);
      ASSERT_GE(d, g.radius[a] + g.radius[b]) << a << " " << b;
    }
  }
  try {
    Random again(7);
    (void)generate_random_packing({{{0, 0, 0}, {0.1, 0.1, 0.1}}, 1000, {0.02, 0.02, false, {}}, {}, false, {}}, again, {});
    FAIL();
  } catch (const GenerateError& e) {
    EXPECT_EQ(e.key(), "");
    EXPECT_NE(std::string(e.what()).find("could place only"), std::string::npos);
  }
}

TEST(Generators, TheBenchmarkSceneBuiltInCodeIsItsTomlText) {
  for (std::size_t n : {1000u, 1003u}) {
    const Scene parsed = parse_scene(bench::dem_bench_scene(n, 10), "bench");
    const bench::DemBenchScene built = bench::dem_bench_world(n);
    ASSERT_EQ(built.particles.size(), parsed.particles.size());
    for (auto member : kParticleArrays)
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ((built.particles.*member)[i], (parsed.particles.*member)[i]);
    EXPECT_EQ(built.particles.id, parsed.particles.id);
    EXPECT_EQ(built.settings.dt, parsed.settings.dt);
    EXPECT_EQ(built.settings.domain.max, parsed.settings.domain.max);
    ASSERT_EQ(built.settings.walls.size(), parsed.settings.walls.size());
    for (std::size_t w = 0; w < built.settings.walls.size(); ++w) {
      EXPECT_EQ(built.settings.walls[w].point, parsed.settings.walls[w].point);
      EXPECT_EQ(built.settings.walls[w].normal, parsed.settings.walls[w].normal);
    }
  }
}

// Spheres up to half the region's width, 4,000 of them: most attempts fail, and each would
// look at every sphere placed so far (they share a few bins); the overlap tests are bounded,
// so the impossible request is refused at once (the fuzzer found it taking minutes).
TEST(Generators, AnImpossibleRandomPackingIsRefusedAtOnce) {
  Random rng(1);
  RandomPackingDef def;
  def.region = {{0.005, 0.005, 0.05}, {0.095, 0.095, 0.29}};
  def.count = 4000;
  def.radius = {1.5e-3, 4.5e-2, false, {}};
  EXPECT_THROW((void)generate_random_packing(def, rng, {}), GenerateError);
}

}  // namespace
}  // namespace cascade
