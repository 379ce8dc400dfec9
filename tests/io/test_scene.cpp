// Scene files: a valid scene loads as written; every kind of mistake is an error naming the
// file, the line and the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include <filesystem>

#include <string>

#include "cascade/core/error.hpp"
#include "cascade/io/scene.hpp"

namespace cascade {
namespace {

const std::string kHead = R"(
[simulation]
dt = 1e-6
steps = 10
gravity = [0, 0, -9.81]

[domain]
min = [0, 0, 0]
max = [1, 1, 1]

[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
friction = 0.4
)";

std::string error_of(const std::string& text) {
  try {
    (void)parse_scene(text, "s.toml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, LoadsParticlesGeneratorsWallsAndOutput) {
  const Scene s = parse_scene(kHead + R"(
[[particles]]
material = "glass"
radius = 0.01
position = [0.5, 0.5, 0.5]
velocity = [1, 0, 0]

[[generate]]
kind = "lattice"
material = "glass"
radius = 0.01
region_min = [0, 0, 0]
region_max = [0.1, 0.1, 0.05]
spacing = 0.025

[[generate]]
kind = "random"
material = "glass"
radius_min = 0.005
radius_max = 0.01
distribution = "lognormal"
region_min = [0.2, 0.2, 0.2]
region_max = [0.4, 0.4, 0.4]
count = 100
seed = 3

[[walls]]
type = "plane"
point = [0, 0, 0]
normal = [0, 0, 2]

[[walls]]
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
material = "glass"

[output]
dir = "results"
every = 5
trajectory = [0, 3]
checkpoint_every = 10
)", "s.toml");
  EXPECT_EQ(s.steps, 10u);
  EXPECT_EQ(s.settings.gravity[2], -9.81);
  // 1 + 4 x 4 x 2 lattice (room 0.08 / 0.025 → 4 per axis; 0.03 / 0.025 → 2) + 100 random.
  EXPECT_EQ(s.particles.size(), 1u + 32u + 100u);
  EXPECT_EQ(s.particles.vx[0], 1.0);
  for (std::size_t i = 33; i < s.particles.size(); ++i) {
    EXPECT_GE(s.particles.radius[i], 0.005);
    EXPECT_LE(s.particles.radius[i], 0.01);
  }
  ASSERT_EQ(s.settings.walls.size(), 7u);
  EXPECT_EQ(s.settings.walls[0].material, -1);
  EXPECT_EQ(s.settings.walls[1].material, 0);
  EXPECT_EQ(s.output.dir, "results");
  EXPECT_EQ(s.output.trajectory, (std::vector<std::uint32_t>{0, 3}));
  EXPECT_EQ(s.output.checkpoint_every, 10u);
}

TEST(Scene, RandomPlacementAvoidsParticlesOfEarlierTables) {
  // A few large spheres first, then many small ones around them: no overlap error.
  const Scene s = parse_scene(kHead + R"(
[[generate]]
kind = "random"
material = "glass"
radius = 0.1
region_min = [0, 0, 0]
region_max = [1, 1, 1]
count = 20

[[generate]]
kind = "random"
material = "glass"
radius = 0.01
region_min = [0, 0, 0]
region_max = [1, 1, 1]
count = 3000
)", "s.toml");
  EXPECT_EQ(s.particles.size(), 3020u);
}

// Built in shares (one per octant, as processes would), a scene gives every process the
// spheres of its box with the ids and values of the whole scene: together exactly the whole.
TEST(Scene, SharesTogetherAreTheWholeSceneWithItsIds) {
  const std::string text = kHead + R"(
[[particles]]
material = "glass"
radius = 0.02
position = [0.5, 0.5, 0.5]

[[generate]]
kind = "lattice"
material = "glass"
radius_min = 0.005
radius_max = 0.01
region_min = [0, 0, 0]
region_max = [1, 1, 0.4]
spacing = 0.05

[[generate]]
kind = "random"
material = "glass"
radius = 0.01
region_min = [0, 0, 0.45]
region_max = [1, 1, 1]
count = 2000
)";
  const Scene whole = parse_scene(text, "s.toml");
  ASSERT_EQ(whole.sphere_count, whole.particles.size());
  std::vector<int> seen(whole.particles.size(), 0);
  std::size_t held = 0;
  for (int octant = 0; octant < 8; ++octant) {
    Box box;
    for (int a = 0; a < 3; ++a) {
      const bool upper = (octant >> a) & 1;
      box.min[a] = upper ? 0.5 : 0.0;
      box.max[a] = upper ? 1.0 : 0.5;
    }
    auto owns = [box](Vec3 x) {
      for (int a = 0; a < 3; ++a)
        if (x[a] < box.min[a] || (x[a] >= box.max[a] && box.max[a] < 1.0)) return false;
      return true;
    };
    const Scene part = parse_scene(text, "s.toml", ".", [&](const Scene&) { return SceneShare{owns, box, {}}; });
    EXPECT_EQ(part.sphere_count, whole.sphere_count);
    held += part.particles.size();
    for (std::size_t i = 0; i < part.particles.size(); ++i) {
      const std::uint32_t id = part.particles.id[i];
      ASSERT_LT(id, whole.particles.size());
      ++seen[id];
      EXPECT_TRUE(owns({part.particles.x[i], part.particles.y[i], part.particles.z[i]}));
      for (auto member : kParticleArrays) EXPECT_EQ((part.particles.*member)[i], (whole.particles.*member)[id]) << id;
      EXPECT_EQ(part.particles.material[i], whole.particles.material[id]);
    }
  }
  EXPECT_EQ(held, whole.particles.size());
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<std::ptrdiff_t>(seen.size()));
}

// Two spheres that overlap across a share's border are found (by the share that keeps the
// smaller one at least), with the message the whole scene gives; under mpirun one process's
// error ends them all.
TEST(Scene, OverlapAcrossSharesIsFoundByTheShareThatHoldsEither) {
  const std::string text = kHead + R"(
[[particles]]
material = "glass"
radius = 0.05
position = [0.46, 0.5, 0.5]

[[particles]]
material = "glass"
radius = 0.01
position = [0.52, 0.5, 0.5]
)";
  const std::string whole = error_of(text);
  ASSERT_NE(whole.find("particle 1 overlaps particle 0"), std::string::npos) << whole;
  int found = 0;
  for (int side = 0; side < 2; ++side) {
    const Box box{{side ? 0.5 : 0.0, 0, 0}, {side ? 1.0 : 0.5, 1, 1}};
    auto owns = [box](Vec3 x) { return x[0] >= box.min[0] && (x[0] < box.max[0] || box.max[0] == 1.0); };
    std::string got;
    try {
      (void)parse_scene(text, "s.toml", ".", [&](const Scene&) { return SceneShare{owns, box, {}}; });
    } catch (const Error& e) {
      got = e.what();
    }
    if (got.empty()) continue;
    EXPECT_EQ(got, whole) << "share " << side;
    ++found;
  }
  EXPECT_GE(found, 1);
}

TEST(Scene, DurationGivesTheStepCount) {
  std::string text = kHead + "[[particles]]\nmaterial = \"glass\"\nradius = 0.01\nposition = [0.5, 0.5, 0.5]\n";
  text.replace(text.find("steps = 10"), 10, "duration = 2e-5");
  EXPECT_EQ(parse_scene(text, "s.toml").steps, 20u);
}

TEST(Scene, ErrorsNameFileLineAndKey) {
  const std::string particle = "[[particles]]\nmaterial = \"glass\"\nradius = 0.01\nposition = [0.5, 0.5, 0.5]\n";
  // Line numbers: kHead starts with a newline, so [simulation] is line 2, dt line 3.
  auto expect = [&](const std::string& text, const std::string& wanted) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(wanted), std::string::npos) << "wanted '" << wanted << "' in: " << e;
  };
  expect(kHead + particle + "[output]\nevery = 3\ncolour = 2\n", "s.toml:24: [output]: unknown key 'colour'");
  {
    std::string t = kHead + particle;
    t.replace(t.find("dt = 1e-6"), 9, "dt = \"fast\"");
    expect(t, "s.toml:3: [simulation]: key 'dt' must be a number");
  }
  {
    std::string t = kHead + particle;
    t.replace(t.find("density = 2500"), 14, "");
    expect(t, "[[materials]]: missing key 'density'");
  }
  expect(kHead + "[[particles]]\nmaterial = \"glass\"\nradius = -0.01\nposition = [0.5, 0.5, 0.5]\n",
         "s.toml:20: [[particles]]: key 'radius' must be positive");
  expect(kHead + "[[particles]]\nmaterial = \"glass\"\nradius = 0.01\nposition = [0.5, 0.5, 1.5]\n",
         "s.toml:18: [[particles]]: particle 0");
  expect(kHead + "[[particles]]\nmaterial = \"steel\"\nradius = 0.01\nposition = [0.5, 0.5, 0.5]\n",
         "s.toml:19: [[particles]]: unknown material 'steel'");
  expect(kHead + particle + particle, "s.toml:22: [[particles]]: particle 1 overlaps particle 0");
  expect(kHead + R"([[generate]]
kind = "lattice"
material = "glass"
radius = 0.01
region_min = [0, 0, 0]
region_max = [0.1, 0.1, 0.1]
spacing = 0.015
)", "s.toml:24: [[generate]]: spacing 0.015");
  expect(kHead + R"([[generate]]
kind = "random"
material = "glass"
radius = 0.05
region_min = [0, 0, 0]
region_max = [0.1, 0.1, 0.1]
count = 50
)", "could place only");
  expect(kHead + particle + "[[walls]]\ntype = \"cylinder\"\n", "[[walls]]: key 'type' must be \"plane\", \"box\" or \"mesh\"");
  expect(kHead + particle + "[simulation2]\n", "scene: unknown key 'simulation2'");
  expect(kHead + particle + "[model]\nkind = \"magic\"\n", "kind must be \"dem\", \"sph\", \"spring-mass\", \"vortex\" or \"fire\"");
  expect("[simulation]\ndt = 1e-6\nsteps = 3\n[domain\n", "s.toml:4:");  // TOML syntax error
  expect(kHead, "no particles");
  {
    std::string t = kHead + particle;
    t.replace(t.find("contact_law") == std::string::npos ? t.find("gravity") : 0, 0, "contact_law = \"magic\"\n");
    expect(t, "contact_law must be");
  }
  {
    std::string t = kHead + particle;
    t.replace(t.find("friction = 0.4"), 14, "friction = 0.4\nwork_of_adhesion = -1");
    expect(t, "s.toml:18: [[materials]]: work_of_adhesion must be a number >= 0 [J/m^2]");
    t = kHead + particle;
    t.replace(t.find("friction = 0.4"), 14, "friction = 0.4\nwork_of_adhesion = 0.05");
    t.replace(t.find("gravity"), 0, "contact_law = \"linear\"\n");
    expect(t, "s.toml:19: [[materials]]: work_of_adhesion (JKR adhesion) needs contact_law = \"hertz-mindlin\"");
  }
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(Scene, ParallelStrategy) {
  const std::string particle = "[[particles]]\nmaterial = \"glass\"\nradius = 0.01\nposition = [0.5, 0.5, 0.5]\n";
  EXPECT_EQ(parse_scene(kHead + particle + "[parallel]\nstrategy = \"pairs\"\n", "s.toml").settings.strategy,
            ForceStrategy::kPairs);
  EXPECT_EQ(parse_scene(kHead + particle, "s.toml").settings.strategy, ForceStrategy::kSpatial);
  try {
    (void)parse_scene(kHead + particle + "[parallel]\nstrategy = \"colouring\"\n", "s.toml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("[parallel]: strategy must be \"spatial\" or \"pairs\""), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(Scene, KeysTheModelWouldIgnoreAreRefusedByName) {
  const std::string particle = "[[particles]]\nmaterial = \"glass\"\nradius = 0.01\nposition = [0.5, 0.5, 0.5]\n";
  auto error = [](const std::string& text) {
    try {
      (void)parse_scene(text, "s.toml");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = error(kHead + particle + "[[walls]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nvelocity = [0, 0, 1]\n");
  EXPECT_NE(e.find("[[walls]]: a plane wall cannot move"), std::string::npos) << e;
  for (const char* key : {"min = [0, 0, 0]", "scale = 2", "margin = 0.001"}) {
    e = error(kHead + particle + "[[walls]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n" + key + "\n");
    EXPECT_NE(e.find("[[walls]]: unknown key '" + std::string(key).substr(0, std::string(key).find(' ')) + "'"), std::string::npos) << e;
  }
  e = error(kHead + particle + "[[walls]]\ntype = \"box\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\nnormal = [0, 0, 1]\n");
  EXPECT_NE(e.find("[[walls]]: unknown key 'normal'"), std::string::npos) << e;
  std::string hertz = kHead;  // the head's law is the default, Hertz–Mindlin
  hertz.replace(hertz.find("gravity"), 0, "normal_stiffness = 1e5\n");
  e = error(hertz + particle);
  EXPECT_NE(e.find("[simulation]: key 'normal_stiffness' applies to contact_law = \"linear\" only"), std::string::npos) << e;
  std::string linear = kHead;
  linear.replace(linear.find("gravity"), 0, "contact_law = \"linear\"\nnormal_stiffness = 1e5\n");
  EXPECT_EQ(error(linear + particle), "");
  std::string narrow = kHead;
  narrow.replace(narrow.find("gravity"), 0, "narrowphase = \"exact\"\n");
  e = error(narrow + particle);
  EXPECT_NE(e.find("key 'narrowphase' applies to mesh particles only"), std::string::npos) << e;
  e = error(kHead + particle + "[output]\nevery = 0\n");
  EXPECT_NE(e.find("[output]: key 'every' must be >= 1"), std::string::npos) << e;
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

// [[insert]] and [[remove]]: a scene may start empty and fill; every mistake is named.
TEST(Scene, InsertAndRemoveTablesAreReadAndTheirMistakesNamed) {
  const std::string insert = R"(
[[insert]]
name = "feed"
material = "glass"
psd = [[0.002, 0.0], [0.004, 1.0]]
cylinder = { base = [0.5, 0.5, 0.5], axis = [0, 0, 2], radius = 0.2, length = 0.3 }
mass_rate = 0.5
start = 0.1
velocity = [0, 0, -1]
[[remove]]
region_min = [0, 0, 0]
region_max = [1, 1, 0.1]
every = 7
)";
  const Scene s = parse_scene(kHead + insert, "s.toml");
  EXPECT_EQ(s.particles.size(), 0u) << "a scene may start empty and be filled";
  ASSERT_EQ(s.inserts.size(), 1u);
  EXPECT_EQ(s.inserts[0].radius.min, 0.001);
  ASSERT_TRUE(s.inserts[0].region.cylinder.has_value());
  EXPECT_EQ(s.inserts[0].region.cylinder->axis[2], 1.0) << "the axis is normalised";
  EXPECT_EQ(s.inserts[0].every, 10000u) << "batches every 0.01 s by default";
  ASSERT_EQ(s.removes.size(), 1u);
  EXPECT_EQ(s.removes[0].name, "outlet0");
  EXPECT_EQ(s.removes[0].every, 7u);
  EXPECT_NEAR(s.settings.skin, 0.3 * 0.001, 1e-15) << "the skin follows the smallest sphere to come";

  auto error = [&](const std::string& table) { return error_of(kHead + table); };
  const std::string base = "[[insert]]\nmaterial = \"glass\"\nradius = 0.01\nregion_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n";
  std::string e = error(base);
  EXPECT_NE(e.find("give one of 'rate'"), std::string::npos) << e;
  e = error(base + "rate = 10\nmass_rate = 1\n");
  EXPECT_NE(e.find("give one of 'rate'"), std::string::npos) << e;
  e = error(base + "rate = -1\n");
  EXPECT_NE(e.find("s.toml:"), std::string::npos) << e;
  e = error(base + "rate = 10\nstop = 0\n");
  EXPECT_NE(e.find("stop must be a time after start"), std::string::npos) << e;
  e = error(base + "rate = 10\nradius_min = 0.01\n");
  EXPECT_NE(e.find("give the sizes as one of"), std::string::npos) << e;
  e = error(base + "rate = 10\ncylinder = { base = [0, 0, 0], radius = 1, length = 1 }\n");
  EXPECT_NE(e.find("not both"), std::string::npos) << e;
  e = error(base + "rate = 10\nflow = 3\n");
  EXPECT_NE(e.find("unknown key 'flow'"), std::string::npos) << e;
  e = error(base + "rate = 10\nname = \"my feed\"\n");
  EXPECT_NE(e.find("column prefix"), std::string::npos) << e;
  e = error("[[insert]]\nmaterial = \"glass\"\npsd = [[0.004, 0.0], [0.002, 1.0]]\nregion_min = [0, 0, 0]\n"
            "region_max = [1, 1, 1]\nrate = 10\n");
  EXPECT_NE(e.find("diameters must increase"), std::string::npos) << e;
  e = error("[[insert]]\nmaterial = \"glass\"\nradius = 1e-6\nregion_min = [0, 0, 0]\nregion_max = [1, 1, 1]\nrate = 10\n");
  EXPECT_NE(e.find("need dt <="), std::string::npos) << e;
  const std::string one = "[[particles]]\nradius = 0.01\nmaterial = \"glass\"\nposition = [0.5, 0.5, 0.5]\n";
  e = error(one + "[[remove]]\nregion_min = [0, 0, 0]\nregion_max = [1, 1, 0]\n");
  EXPECT_NE(e.find("region_max must be greater"), std::string::npos) << e;
  e = error(one + "[[remove]]\nregion_min = [0, 0, 0]\nregion_max = [1, 1, 1]\nevery = 0\n");
  EXPECT_NE(e.find("every"), std::string::npos) << e;

  // A face of a mesh: particles enter in front of it, along the velocity (or `direction`).
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "cascade_scene_face";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "inlet.obj") << "v 0 0 0\nv 0.2 0 0\nv 0.2 0.2 0\nv 0 0.2 0\nf 1 2 3\nf 1 3 4\n";
  const std::string face = "[[insert]]\nmaterial = \"glass\"\nradius = 0.01\nfile = \"inlet.obj\"\n"
                           "position = [0.4, 0.4, 0.9]\nrate = 100\n";
  const Scene f = parse_scene(kHead + face + "velocity = [0, 0, -2]\n", "s.toml", dir.string());
  ASSERT_TRUE(f.inserts[0].region.face.has_value());
  EXPECT_EQ(f.inserts[0].region.face->triangles.size(), 2u);
  EXPECT_DOUBLE_EQ(f.inserts[0].region.face->triangles[0][1][0], 0.6) << "shifted by position";
  EXPECT_EQ(f.inserts[0].region.face->direction[2], -1.0) << "along the velocity";
  EXPECT_NEAR(f.inserts[0].region.face->length, 0.03, 1e-15) << "default: 1.5 largest diameters";
  auto face_error = [&](const std::string& extra) {
    try {
      (void)parse_scene(kHead + face + extra, "s.toml", dir.string());
    } catch (const Error& err) {
      return std::string(err.what());
    }
    return std::string("no error");
  };
  e = face_error("");
  EXPECT_NE(e.find("a face needs the direction particles enter along"), std::string::npos) << e;
  e = face_error("direction = [0, 0, -1]\nlength = 0.01\n");
  EXPECT_NE(e.find("length must hold the largest sphere"), std::string::npos) << e;
  e = face_error("velocity = [0, 0, -1]\nregion_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n");
  EXPECT_NE(e.find("give one region"), std::string::npos) << e;
  e = error(base + "refill = \"drain\"\n");
  EXPECT_NE(e.find("refill = \"drain\" names no [[remove]] outlet"), std::string::npos) << e;
  e = error(base + "refill = \"drain\"\nrate = 3\n");
  EXPECT_NE(e.find("give one of 'rate'"), std::string::npos) << e;
  e = error(base + "rate = 10\nlength = 0.1\n");
  EXPECT_NE(e.find("'length' goes with a face"), std::string::npos) << e;
}

}  // namespace
}  // namespace cascade
