// The scene builder's generators (dem/generators.hpp) without a scene file: lattice counts and
// positions, random packings without overlap, refusals naming their setting, and the
// benchmark's scene built with them equal, particle for particle, to its TOML text parsed.
#include <gtest/gtest.h>

#include <algorithm>
#include <barrier>
#include <cmath>
#include <thread>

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

// A tiled random packing: exactly N spheres, none overlapping another or one already there,
// all inside the region, places 0 … N − 1 once each, and as many in every tenth of the region as
// its volume's share (the tiles' counts differ by one at most).
TEST(Generators, ATiledRandomPackingPlacesItsCountEvenlyWithoutOverlap) {
  const std::vector<double> x{0.5}, y{0.5}, z{0.5}, r{0.2};
  const TiledPackingDef def{{{0, 0, 0}, {1, 1, 1}}, 3000, {0.01, 0.02, true, {}}, 11, 0.2};
  const TiledSpheres g = generate_tiled_packing(def, {x, y, z, r});
  ASSERT_EQ(g.centre.size(), 3000u);
  std::vector<int> seen(3000, 0);
  std::array<int, 10> slab{};
  for (std::size_t a = 0; a < g.centre.size(); ++a) {
    ASSERT_LT(g.place[a], 3000u);
    ++seen[g.place[a]];
    EXPECT_GE(g.radius[a], 0.01);
    EXPECT_LE(g.radius[a], 0.02);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(g.centre[a][k], g.radius[a]);
      EXPECT_LE(g.centre[a][k], 1 - g.radius[a]);
    }
    EXPECT_GE(std::hypot(g.centre[a][0] - 0.5, g.centre[a][1] - 0.5, g.centre[a][2] - 0.5), 0.2 + g.radius[a]);
    for (std::size_t b = 0; b < a; ++b) {
      const double d = std::hypot(g.centre[a][0] - g.centre[b][0], g.centre[a][1] - g.centre[b][1], g.centre[a][2] - g.centre[b][2]);
      ASSERT_GE(d, g.radius[a] + g.radius[b]) << a << " " << b;
    }
    ++slab[std::min(9, static_cast<int>(g.centre[a][2] * 10))];
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), 3000);
  // The slabs beside the sphere of 0.2 hold less; the others 300 each, within the tiles' rounding
  // and the edges (tiles of 0.2 or so straddle the slabs).
  for (int k : {0, 1, 8, 9}) EXPECT_NEAR(slab[static_cast<std::size_t>(k)], 300, 60) << "slab " << k;
  // The same seed, the same packing; another seed, another.
  const TiledSpheres again = generate_tiled_packing(def, {x, y, z, r});
  EXPECT_EQ(again.centre, g.centre);
  TiledPackingDef other = def;
  other.seed = 12;
  EXPECT_NE(generate_tiled_packing(other, {x, y, z, r}).centre, g.centre);
  try {
    (void)generate_tiled_packing({{{0, 0, 0}, {0.1, 0.1, 0.1}}, 1000, {0.02, 0.02, false, {}}, 7, 0}, {});
    FAIL();
  } catch (const GenerateError& e) {
    EXPECT_EQ(e.key(), "");
    EXPECT_NE(std::string(e.what()).find("could place only"), std::string::npos) << e.what();
  }
}

// Three "processes" (threads, each owning a slab of the region along x) fill only their tiles and
// exchange each round's spheres as Halo::share_near does: the spheres each holds in its slab are
// the one-process packing's, place for place and bit for bit, and it never holds all of them.
TEST(Generators, ATiledRandomPackingBuiltInSlabsIsTheWholeOne) {
  constexpr std::size_t kCount = 8000;
  const TiledPackingDef def{{{0, 0, 0}, {0.6, 0.1, 0.1}}, kCount, {0.002, 0.003, false, {}}, 5, 0.003};
  const std::vector<double> ex{0.2, 0.3}, ey{0.05, 0.05}, ez{0.05, 0.05}, er{0.003, 0.003};
  const TiledSpheres whole = generate_tiled_packing(def, {ex, ey, ez, er});
  ASSERT_EQ(whole.centre.size(), kCount);
  constexpr int kParts = 3;
  auto slab_of = [](const Vec3& c) { return std::min(kParts - 1, static_cast<int>(c[0] / 0.2)); };
  std::vector<std::vector<double>> outbox(kParts);
  std::barrier sync(kParts);
  std::vector<TiledSpheres> parts(kParts);
  std::vector<std::thread> threads;
  for (int me = 0; me < kParts; ++me)
    threads.emplace_back([&, me] {
      TileShare share;
      share.fills = [&](Vec3 c) { return slab_of(c) == me; };
      share.exchange = [&](std::span<const double> rows, std::size_t fields, double width) {
        outbox[static_cast<std::size_t>(me)].assign(rows.begin(), rows.end());
        sync.arrive_and_wait();
        std::vector<double> in;
        for (int from = 0; from < kParts; ++from) {
          if (from == me) continue;
          const std::vector<double>& o = outbox[static_cast<std::size_t>(from)];
          for (std::size_t q = 0; q + fields <= o.size(); q += fields) {
            const double gap = std::max({0.0, 0.2 * me - o[q], o[q] - 0.2 * (me + 1)});
            if (gap < width) in.insert(in.end(), o.begin() + static_cast<std::ptrdiff_t>(q), o.begin() + static_cast<std::ptrdiff_t>(q + fields));
          }
        }
        sync.arrive_and_wait();
        return in;
      };
      // This part's existing spheres only (the exchange brings the others').
      std::vector<double> x, y, z, r;
      for (std::size_t k = 0; k < ex.size(); ++k)
        if (slab_of({ex[k], ey[k], ez[k]}) == me) x.push_back(ex[k]), y.push_back(ey[k]), z.push_back(ez[k]), r.push_back(er[k]);
      parts[static_cast<std::size_t>(me)] = generate_tiled_packing(def, {x, y, z, r}, &share);
    });
  for (std::thread& t : threads) t.join();
  std::vector<int> held(kCount, 0);
  for (int me = 0; me < kParts; ++me) {
    const TiledSpheres& p = parts[static_cast<std::size_t>(me)];
    EXPECT_LT(p.centre.size(), 3 * kCount / 4) << "part " << me << " holds nearly everything";
    for (std::size_t k = 0; k < p.centre.size(); ++k) {
      const std::size_t at = static_cast<std::size_t>(
          std::find(whole.place.begin(), whole.place.end(), p.place[k]) - whole.place.begin());
      ASSERT_LT(at, whole.place.size());
      ASSERT_EQ(p.centre[k], whole.centre[at]) << "part " << me << ", place " << p.place[k];
      ASSERT_EQ(p.radius[k], whole.radius[at]);
      if (slab_of(p.centre[k]) == me) ++held[p.place[k]];
    }
  }
  EXPECT_EQ(std::count(held.begin(), held.end(), 1), static_cast<std::ptrdiff_t>(kCount)) << "a sphere no part holds, or two";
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
