// Scenes of triangulated particles: [[shapes]], particles and generators with `shape`, mesh
// walls from files; each mistake named with file, line and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/io/scene.hpp"

namespace cascade {
namespace {

const std::string kHead = R"(
[simulation]
dt = 1e-5
steps = 10
gravity = [0, 0, -9.81]

[domain]
min = [-1, -1, -1]
max = [1, 1, 1]

[[materials]]
name = "rock"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
friction = 0.4

[[shapes]]
name = "cube"
generator = "box"
size = [0.02, 0.02, 0.02]
margin = 0.0005
)";

std::string error_of(const std::string& text, const std::string& dir = ".") {
  try {
    (void)parse_scene(text, "s.toml", dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MeshScene, ShapesParticlesAndGeneratorsBecomeRigidBodies) {
  const Scene s = parse_scene(kHead + R"(
[[shapes]]
name = "rock"
generator = "granulate"
points = 12
radius = 0.01
margin = 0.0005

[[particles]]
shape = "cube"
material = "rock"
position = [0, 0, 0.5]
orientation = [0.7071067811865476, 0, 0, 0.7071067811865476]
velocity = [0, 0, -1]

[[generate]]
kind = "lattice"
shape = "rock"
material = "rock"
region_min = [-0.1, -0.1, 0]
region_max = [0.1, 0.1, 0.03]
spacing = 0.025
)", "s.toml");
  ASSERT_TRUE(s.is_mesh());
  EXPECT_EQ(s.particles.size(), 0u);
  EXPECT_EQ(s.mesh.shapes.size(), 2u);
  const RigidBodies& b = s.mesh.bodies;
  ASSERT_GT(b.size(), 10u);
  EXPECT_EQ(b.shape[0], 0);
  EXPECT_EQ(b.shape[1], 1);
  EXPECT_NEAR(b.mass[0], 2500 * 8e-6, 1e-12);
  EXPECT_DOUBLE_EQ(b.vz[0], -1);
  // Generated granulates get random orientations: not all equal.
  EXPECT_NE(b.qw[1], b.qw[2]);
  EXPECT_EQ(s.mesh.settings.method, narrowphase::Method::kExact);
}

// A sphere among mesh particles makes a world of both groups (docs/world.md), ids kept.
TEST(MeshScene, SpheresAndShapesTogetherMakeAWorld) {
  const Scene s = parse_scene(kHead + "[[particles]]\nshape = \"cube\"\nmaterial = \"rock\"\nposition = [0, 0, 0]\n"
                                      "[[particles]]\nradius = 0.01\nmaterial = \"rock\"\nposition = [0.5, 0, 0]\n",
                              "s.toml");
  ASSERT_TRUE(s.is_world());
  ASSERT_EQ(s.particles.size(), 1u);
  ASSERT_EQ(s.mesh.bodies.size(), 1u);
  EXPECT_EQ(s.particles.id[0], 1u);
  EXPECT_EQ(s.mesh.bodies.id[0], 0u);
}

TEST(MeshScene, MistakesAreNamed) {
  EXPECT_NE(error_of(kHead + "[[particles]]\nshape = \"sphere\"\nmaterial = \"rock\"\nposition = [0, 0, 0]\n")
                .find("s.toml:25: [[particles]]: unknown shape 'sphere'"),
            std::string::npos)
      << error_of(kHead + "[[particles]]\nshape = \"sphere\"\nmaterial = \"rock\"\nposition = [0, 0, 0]\n");
  EXPECT_NE(error_of(kHead + "[[particles]]\nshape = \"cube\"\nradius = 0.1\nmaterial = \"rock\"\nposition = [0, 0, 0]\n")
                .find("either 'shape' or a radius"),
            std::string::npos);
  const std::string no_margin = R"(
[simulation]
dt = 1e-5
steps = 1
[domain]
min = [-1, -1, -1]
max = [1, 1, 1]
[[materials]]
name = "rock"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
[[shapes]]
name = "ball"
generator = "icosphere"
radius = 0.1
)";
  EXPECT_NE(error_of(no_margin).find("[[shapes]]: missing key 'margin'"), std::string::npos)
      << error_of(no_margin);
  EXPECT_NE(error_of(no_margin + "margin = 0.001\ngenerator2 = 1\n").find("unknown key 'generator2'"), std::string::npos);
  EXPECT_NE(error_of(kHead + "[[shapes]]\nname = \"x\"\ngenerator = \"teapot\"\nmargin = 0.1\n").find("generator must be"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[shapes]]\nname = \"cube\"\ngenerator = \"box\"\nsize = [1, 1, 1]\nmargin = 0.1\n")
                .find("defined twice"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[shapes]]\nname = \"f\"\nfile = \"nowhere.stl\"\nmargin = 0.1\n").find("nowhere.stl"),
            std::string::npos);
  const std::string unused = kHead + "[[particles]]\nradius = 0.01\nmaterial = \"rock\"\nposition = [0, 0, 0]\n";
  EXPECT_NE(error_of(unused).find("no particle uses one"), std::string::npos) << error_of(unused);
}

class MeshSceneFiles : public ::testing::Test {
 protected:
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "cascade_test_mesh_scene";
  void SetUp() override { std::filesystem::create_directories(dir / "meshes"); }
  void TearDown() override { std::filesystem::remove_all(dir); }
};

TEST_F(MeshSceneFiles, AnOpenMeshIsRefusedWithItsTriangleAndMeshWallsNeedNotBeClosed) {
  // A tetrahedron missing its last face.
  std::ofstream(dir / "meshes" / "open.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n";
  const std::string shape = kHead + "[[shapes]]\nname = \"lid\"\nfile = \"meshes/open.obj\"\nmargin = 0.01\n";
  const std::string e = error_of(shape, dir.string());
  EXPECT_NE(e.find("s.toml:24: [[shapes]]: shape lid: triangle"), std::string::npos) << e;
  EXPECT_NE(e.find("not closed"), std::string::npos) << e;
  const Scene s = parse_scene(kHead + R"(
[[particles]]
shape = "cube"
material = "rock"
position = [0, 0, 0.5]

[[walls]]
type = "mesh"
file = "meshes/open.obj"
scale = 0.5
position = [0, 0, -0.5]
)", "s.toml", dir.string());
  ASSERT_EQ(s.mesh.bodies.size(), 2u);
  EXPECT_EQ(s.mesh.bodies.inv_mass[1], 0.0) << "a wall is fixed";
  EXPECT_EQ(s.mesh.shapes.back().mesh.triangles.size(), 3u);
}

TEST(MeshScene, MeshWallsNeedShapeParticles) {
  const std::string spheres = R"(
[simulation]
dt = 1e-6
steps = 1
[domain]
min = [-1, -1, -1]
max = [1, 1, 1]
[[materials]]
name = "rock"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
[[particles]]
radius = 0.01
material = "rock"
position = [0, 0, 0]
[[walls]]
type = "mesh"
file = "x.stl"
)";
  EXPECT_NE(error_of(spheres).find("x.stl"), std::string::npos) << error_of(spheres);
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

// A drum: spheres in a mesh wall that turns about an axis point on a schedule, and a belt.
TEST(MeshScene, MeshWallsMoveTurnAndCarryASurfaceVelocity) {
  const std::string dir = std::string(CASCADE_SCENES);
  const std::string head = kHead + R"(
[[particles]]
radius = 0.005
material = "rock"
position = [0, 0, 0]
)";
  const Scene s = parse_scene(head + R"(
[[walls]]
type = "mesh"
name = "drum"
file = "meshes/drum.obj"
axis_point = [0, 0.01, 0]
motion = [{ time = 0, angular_velocity = [0, 0, 0] }, { time = 1, angular_velocity = [0, 2, 0], velocity = [0, 0, 1] }]

[[walls]]
type = "mesh"
file = "meshes/drum.obj"
position = [0, 0, 0.5]
scale = 0.5
surface_velocity = [1, 0, 0]

[[walls]]
type = "mesh"
file = "meshes/drum.obj"
position = [0, 0, -0.5]
scale = 0.5
velocity = [0, 0, 0.1]
)", "s.toml", dir);
  ASSERT_TRUE(s.is_world());
  const auto& motions = s.mesh.settings.wall_motions;
  ASSERT_EQ(motions.size(), 2u) << "a constant velocity needs no motion";
  EXPECT_EQ(motions[0].motion.schedule.size(), 2u);
  EXPECT_EQ(motions[0].motion.schedule[1].angular_velocity[1], 2.0);
  EXPECT_EQ(motions[0].motion.axis_point[1], 0.01);
  EXPECT_EQ(motions[1].motion.surface_velocity[0], 1.0);
  EXPECT_EQ(motions[1].motion.axis_point[2], 0.5) << "the axis point defaults to the wall's position";
  ASSERT_EQ(s.mesh.wall_names.size(), 3u);
  EXPECT_EQ(s.mesh.wall_names[0].second, "drum");
  EXPECT_EQ(s.mesh.wall_names[1].second, "wall1");
  EXPECT_EQ(s.mesh.bodies.vz.back(), 0.1);

  auto error = [&](const std::string& walls) { return error_of(head + walls, dir); };
  std::string e = error("[[walls]]\ntype = \"mesh\"\nfile = \"meshes/drum.obj\"\nvelocity = [0, 0, 1]\n"
                        "motion = [{ time = 0, velocity = [0, 0, 1] }]\n");
  EXPECT_NE(e.find("give either 'velocity' or a 'motion' schedule"), std::string::npos) << e;
  e = error("[[walls]]\ntype = \"mesh\"\nfile = \"meshes/drum.obj\"\n"
            "motion = [{ time = 1, velocity = [0, 0, 1] }, { time = 0.5 }]\n");
  EXPECT_NE(e.find("s.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("must increase"), std::string::npos) << e;
  e = error("[[walls]]\ntype = \"mesh\"\nfile = \"meshes/drum.obj\"\nmotion = [{ velocity = [0, 0, 1] }]\n");
  EXPECT_NE(e.find("time"), std::string::npos) << e;
  e = error("[[walls]]\ntype = \"mesh\"\nfile = \"meshes/drum.obj\"\nmotion = [{ time = 0, spin = [0, 0, 1] }]\n");
  EXPECT_NE(e.find("unknown key 'spin'"), std::string::npos) << e;
  e = error("[[walls]]\ntype = \"plane\"\npoint = [0, 0, -0.5]\nnormal = [0, 0, 1]\nangular_velocity = [0, 0, 1]\n");
  EXPECT_NE(e.find("a plane wall cannot move"), std::string::npos) << e;
  e = error("[[walls]]\ntype = \"mesh\"\nname = \"my drum\"\nfile = \"meshes/drum.obj\"\n");
  EXPECT_NE(e.find("column prefix"), std::string::npos) << e;
  e = error("[[walls]]\ntype = \"mesh\"\nfile = \"meshes/drum.obj\"\nangular_velocity = [0, nan, 0]\n");
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
}

}  // namespace
}  // namespace cascade
