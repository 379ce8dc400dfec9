// Malformed files of every kind Cascade reads: each must end in a cascade::Error that names the
// file (and the line or key where there is one) — never a crash, a hang, an allocation sized by
// a number in the file, or a wrapped-around count. Each case here was a crash, a hang or an
// out-of-memory before it was fixed (tests/fuzz/ finds more of the same).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/geometry/shapes.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/io/frame_reader.hpp"
#include "cascade/io/scene.hpp"
#include "support/error_message.hpp"

namespace cascade {
namespace {

namespace fs = std::filesystem;

std::string scene_error(const std::string& text) {
  return test::error_message([&] { (void)parse_scene(text, "s.toml"); });
}

const std::string kHead = R"([simulation]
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
)";

fs::path scratch_dir() {
  const fs::path d = fs::temp_directory_path() / ("cascade_malformed_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

fs::path write(const std::string& name, const std::string& bytes) {
  const fs::path p = scratch_dir() / name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(Checked, ProductsAndConversionsRefuseWhatDoesNotFit) {
  EXPECT_EQ(checked_mul(1ull << 32, 1ull << 32), std::nullopt);  // 2^64 wraps to 0
  EXPECT_EQ(checked_mul(3, 5), 15u);
  EXPECT_EQ(checked_product({1ull << 32, 1ull << 32, 1}, ~0ull), std::nullopt);
  EXPECT_EQ(checked_product({10, 10, 10}, 999), std::nullopt);
  EXPECT_EQ(checked_product({10, 10, 10}, 1000), 1000u);
  EXPECT_EQ(count_from_double(std::nan(""), 10), std::nullopt);
  EXPECT_EQ(count_from_double(-1.0, 10), std::nullopt);
  EXPECT_EQ(count_from_double(1e300, ~0ull), std::nullopt);
  EXPECT_EQ(count_from_double(7.9, 10), 7u);
}

TEST(MalformedScene, GeneratorCountsThatWouldWrapAroundAreRefused) {
  // Random placement over 2^32 x 2^32 x 1 bins: the product was 0, an empty vector indexed.
  EXPECT_NE(scene_error(kHead + R"(
[[generate]]
kind = "random"
material = "glass"
radius = 0.5
region_min = [0, 0, 0]
region_max = [4294967296, 4294967296, 1]
count = 1
)").find("s.toml:"), std::string::npos);
  // A lattice of 2^32 x 2^32 x 1 cells passed the 10^8 limit by wrapping to 0.
  const std::string lattice = scene_error(kHead + R"(
[[generate]]
kind = "lattice"
material = "glass"
radius = 0.25
spacing = 1
region_min = [0, 0, 0]
region_max = [4294967296.5, 4294967296.5, 0.6]
)");
  EXPECT_NE(lattice.find("10^8"), std::string::npos) << lattice;
  // A region of 1e300: the cell count was cast from a double past 2^64.
  EXPECT_NE(scene_error(kHead + R"(
[[generate]]
kind = "random"
material = "glass"
radius = 0.5
region_min = [0, 0, 0]
region_max = [1e300, 1e300, 1e300]
count = 1
)").find("too large"), std::string::npos);
  EXPECT_NE(scene_error(kHead + R"(
[[generate]]
kind = "random"
material = "glass"
radius = 0.001
region_min = [0, 0, 0]
region_max = [1, 1, 1]
count = 9223372036854775807
)").find("limit"), std::string::npos);
}

TEST(MalformedScene, StepCountsSizesAndShapesAreBounded) {
  const std::string sim = R"([simulation]
dt = 1e-30
duration = 1e10
)";
  std::string e = scene_error(sim + kHead.substr(kHead.find("[domain]")));
  EXPECT_NE(e.find("s.toml:3: [simulation]: duration / dt"), std::string::npos) << e;
  e = scene_error(kHead + "[render]\nsize = [4294967360, 100]\n");  // truncated to 64 before the check
  EXPECT_NE(e.find("1 .. 16384"), std::string::npos) << e;
  e = scene_error(kHead + R"(
[[shapes]]
name = "rock"
generator = "granulate"
points = 30000000
radius = 0.01
margin = 0.001
)");
  EXPECT_NE(e.find("points"), std::string::npos) << e;
  e = scene_error(kHead + "[parallel]\nranks = [4294967297, 1, 1]\n");
  EXPECT_NE(e.find("ranks"), std::string::npos) << e;
}

// A fluid in a sphere scene ([sph] + [[fluid]]): each half alone, what it cannot meet yet, and
// its keys are refused by name and line.
TEST(MalformedScene, AFluidAmongSpheresIsCheckedByName) {
  const std::string sphere = "[[particles]]\nmaterial = \"glass\"\nradius = 0.05\nposition = [0.5, 0.5, 0.8]\n";
  const std::string sph = "[sph]\nspacing = 0.02\n", block = "[[fluid]]\nmin = [0, 0, 0]\nmax = [1, 1, 0.4]\n";
  std::string e = scene_error(kHead + sphere + block);
  EXPECT_NE(e.find("lattice blocks need an [sph] or a [spring_mass] table"), std::string::npos) << e;
  e = scene_error(kHead + sphere + sph);
  EXPECT_NE(e.find("[sph]: no particles: add [[fluid]] blocks"), std::string::npos) << e;
  e = scene_error(kHead + sphere + sph + "[spring_mass]\nradius = 0.01\nspring = 100\n" + block);
  EXPECT_NE(e.find("a scene holds one fluid"), std::string::npos) << e;
  e = scene_error(kHead + sphere + sph + block + "[[soft_bodies]]\nmin = [0, 0, 0.5]\nmax = [0.2, 0.2, 0.7]\n");
  EXPECT_NE(e.find("[[soft_bodies]] are spring-mass lattices"), std::string::npos) << e;
  e = scene_error(kHead + sphere + "[sph]\nspacing = 0.02\nkind = \"sph\"\n" + block);
  EXPECT_NE(e.find("s.toml:19: [sph]: unknown key 'kind'"), std::string::npos) << e;
  e = scene_error(kHead + sph + block);
  EXPECT_NE(e.find("no particles"), std::string::npos) << e;
  e = scene_error(kHead + sphere + "[sph]\nspacing = 0.02\nsolver = \"iisph\"\n" + block);
  EXPECT_NE(e.find("iisph"), std::string::npos) << e;
  e = scene_error(kHead + sphere + sph + "[[fluid]]\nmin = [0, 0, 0]\nmax = [1, 1, 1.2]\n");
  EXPECT_NE(e.find("reaches outside the domain"), std::string::npos) << e;
}

TEST(MalformedScene, DeepKeysAndNestingAreRefusedBeforeParsing) {
  std::string key = "a";
  for (int i = 0; i < 50000; ++i) key += ".a";
  std::string e = scene_error(kHead + key + " = 1\n");
  EXPECT_NE(e.find("s.toml:13: a key of more than 64 dotted parts"), std::string::npos) << e;
  e = scene_error(kHead + "x = " + std::string(100000, '[') + std::string(100000, ']') + "\n");
  EXPECT_NE(e.find("nested deeper than 64"), std::string::npos) << e;
  // Dots and brackets inside strings and comments are not keys.
  const std::string fine = std::string(200, '.') + std::string(100, '[');
  e = scene_error(kHead + "# " + fine + "\n[output]\ndir = \"" + fine + "\"\n");
  EXPECT_EQ(e.find("dotted"), std::string::npos) << e;
  EXPECT_EQ(e.find("nested"), std::string::npos) << e;
}

TEST(MalformedObj, FaceIndicesVerticesAndPolygonsAreChecked) {
  const std::string tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
  std::string e = test::error_message([&] { (void)geometry::parse_obj(tetra + "f 1 2 999999\n", "m.obj"); });
  EXPECT_NE(e.find("m.obj: face 1 refers to vertex 999999, but there are 4"), std::string::npos) << e;
  e = test::error_message([&] { (void)geometry::parse_obj(tetra + "f\n", "m.obj"); });
  EXPECT_NE(e.find("m.obj:5: a face needs at least 3 vertices"), std::string::npos) << e;
  e = test::error_message([&] { (void)geometry::parse_obj("v 1e999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "m.obj"); });
  EXPECT_NE(e.find("m.obj:1: vertex coordinate '1e999' is not a finite number"), std::string::npos) << e;
  e = test::error_message([&] { (void)geometry::parse_obj("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "m.obj"); });
  EXPECT_NE(e.find("m.obj:1: vertex coordinate 'nan'"), std::string::npos) << e;
  std::string polygon, face = "f";
  for (int i = 1; i <= 200000; ++i) {  // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "v " + ...
    const std::string k = std::to_string(i);
    polygon.append("v ").append(k).append(" 0 0\n");
    face.append(" ").append(k);
  }
  e = test::error_message([&] { (void)geometry::parse_obj(polygon + face + "\n", "m.obj"); });
  EXPECT_NE(e.find("m.obj:200001: a face of 200000 vertices"), std::string::npos) << e;
  // Negative (relative) indices that reach before the first vertex.
  e = test::error_message([&] { (void)geometry::parse_obj(tetra + "f -1 -2 -9\n", "m.obj"); });
  EXPECT_NE(e.find("m.obj"), std::string::npos) << e;
  // The same checks hold for a mesh built in code and handed to a wall.
  geometry::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 7}};
  e = test::error_message([&] { (void)MeshShape::boundary("floor", m, 0.001); });
  EXPECT_NE(e.find("uses vertex 7"), std::string::npos) << e;
}

TEST(MalformedVtp, CountsAndConnectivityAreChecked) {
  auto frame = [](const std::string& points, const std::string& positions, const std::string& connectivity) {
    return "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"" + points +
           "\"><Points><DataArray Name=\"position\" NumberOfComponents=\"3\">" + positions +
           "</DataArray></Points><Polys><DataArray Name=\"connectivity\">" + connectivity +
           "</DataArray></Polys></Piece></PolyData></VTKFile>";
  };
  const std::string ok_points = "0 0 0 1 0 0 0 1 0";
  EXPECT_EQ(test::error_message([&] { (void)read_frame_vtp(write("ok.vtp", frame("3", ok_points, "0 1 2")).string()); }), "");
  // 3 * 6148914691236517206 wraps to 2: the check passed and the triangles read past the end.
  std::string e = test::error_message([&] { (void)read_frame_vtp(write("wrap.vtp", frame("6148914691236517206", "0 0", "0 1 2")).string()); });
  EXPECT_NE(e.find("wrap.vtp: the positions do not match NumberOfPoints"), std::string::npos) << e;
  e = test::error_message([&] { (void)read_frame_vtp(write("neg.vtp", frame("3", ok_points, "0 -1 2")).string()); });
  EXPECT_NE(e.find("not a point index"), std::string::npos) << e;
  e = test::error_message([&] { (void)read_frame_vtp(write("nan.vtp", frame("3", ok_points, "0 nan 2")).string()); });
  EXPECT_NE(e.find("not a point index"), std::string::npos) << e;
  e = test::error_message([&] { (void)read_frame_vtp(write("big.vtp", frame("3", ok_points, "0 1e300 2")).string()); });
  EXPECT_NE(e.find("not a point index"), std::string::npos) << e;
  e = test::error_message([&] { (void)read_frame_vtp(write("count.vtp", frame("-5", ok_points, "0 1 2")).string()); });
  EXPECT_NE(e.find("is not a count"), std::string::npos) << e;
  // A point array shorter than the points (the renderer indexed it by point).
  const std::string short_radius =
      "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"3\"><Points><DataArray Name=\"position\" "
      "NumberOfComponents=\"3\">" + ok_points + "</DataArray></Points><PointData><DataArray Name=\"radius\">1"
      "</DataArray></PointData></Piece></PolyData></VTKFile>";
  e = test::error_message([&] { (void)read_frame_vtp(write("short.vtp", short_radius).string()); });
  EXPECT_NE(e.find("point array radius holds 1 values for 3 points"), std::string::npos) << e;
}

// A two-particle state near a floor, checkpointed after a few steps (both touch: springs set).
struct CheckpointFixture {
  DemSettings s;
  fs::path file;
  CheckpointFixture() {
    s.dt = 1e-6;
    s.gravity = {0, 0, -9.81};
    s.domain = Box{{-0.1, -0.1, 0}, {0.1, 0.1, 0.2}};
    Material m;
    m.name = "glass";
    m.density = 2500, m.youngs_modulus = 5e7, m.poisson_ratio = 0.3, m.restitution = 0.5, m.friction = 0.4;
    s.materials = {m};
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    Particles p;
    p.add(0, 0.001, m, 0, {0, 0, 0.000999}, {0.1, 0, 0}, {0, 0, 0});
    p.add(1, 0.001, m, 0, {0.001998, 0, 0.000999}, {-0.1, 0, 0}, {0, 0, 0});
    DemSystem sys(s, p);
    sys.advance(10);
    file = write_checkpoint(scratch_dir().string(), sys.state(), s);
  }
  // The checkpoint with the 8 bytes at `offset` replaced by `value`.
  template <class T>
  fs::path patched(const std::string& name, std::size_t offset, T value) const {
    std::string bytes = slurp(file);
    std::memcpy(&bytes[offset], &value, sizeof value);
    return write(name, bytes);
  }
  std::string resume_error(const fs::path& path) const {
    return test::error_message([&] {
      DemSystem::State st = read_checkpoint(path.string(), s);
      Particles none;
      none.add(0, 0.001, s.materials[0], 0, {0, 0, 0.01}, {0, 0, 0}, {0, 0, 0});
      none.add(1, 0.001, s.materials[0], 0, {0.01, 0, 0.01}, {0, 0, 0}, {0, 0, 0});
      DemSystem sys(s, none);
      sys.restore(std::move(st));
    });
  }
};

// Byte offsets in a sphere checkpoint: magic 12, version 4, counts n, materials, walls, step,
// rebuilds (8 each), time 8, then arrays (a count of 8 bytes, then the elements).
constexpr std::size_t kTime = 12 + 4 + 5 * 8;
constexpr std::size_t kFirstArray = kTime + 8;
std::size_t array_at(std::size_t index, std::size_t n) {  // the index-th per-particle double array
  return kFirstArray + index * (8 + 8 * n);
}

TEST(MalformedCheckpoint, SizesAreBoundedByTheFileAndTheSentinelIsGone) {
  const CheckpointFixture f;
  EXPECT_EQ(f.resume_error(f.file), "");
  // A count of 2^64 - 1 was the reader's "no expected size": every check was off.
  std::string e = f.resume_error(f.patched("all_ones.bin", kFirstArray, ~std::uint64_t{0}));
  EXPECT_NE(e.find("all_ones.bin: corrupt checkpoint (an array holds"), std::string::npos) << e;
  // The neighbour list (no expected size): a count of 2^39 in a small file was allocated first.
  const std::size_t nbr_begin = array_at(18, 2) + 2 * (8 + 4 * 2);  // after 18 doubles, id and material
  const std::size_t nbr = nbr_begin + 8 + 4 * 3;
  e = f.resume_error(f.patched("huge.bin", nbr, std::uint64_t{1} << 39));
  EXPECT_NE(e.find("huge.bin: truncated checkpoint (an array of 549755813888 elements"), std::string::npos) << e;
}

TEST(MalformedCheckpoint, StatesThatCannotBeRestoredAreRefused) {
  const CheckpointFixture f;
  const std::size_t n = 2;
  const std::size_t nbr_begin = array_at(18, n) + 2 * (8 + 4 * n);
  // Offsets that go down (row 0 ends past the list: the heap overflow on resume).
  std::string e = f.resume_error(f.patched("rows.bin", nbr_begin + 8 + 4, std::uint32_t{1000}));
  EXPECT_NE(e.find("inconsistent neighbour list"), std::string::npos) << e;
  e = f.resume_error(f.patched("inv_mass.bin", array_at(16, n) + 8, -1.0));
  EXPECT_NE(e.find("particle 0: mass and moment of inertia must be positive"), std::string::npos) << e;
  e = f.resume_error(f.patched("inertia.bin", array_at(17, n) + 8 + 8, 0.0));
  EXPECT_NE(e.find("particle 1: mass and moment of inertia"), std::string::npos) << e;
  const std::size_t ids = array_at(18, n);
  e = f.resume_error(f.patched("twin.bin", ids + 8 + 4, std::uint32_t{0}));
  EXPECT_NE(e.find("particle 0: the id is given to two particles"), std::string::npos) << e;
  e = f.resume_error(f.patched("time.bin", kTime, std::nan("")));
  EXPECT_NE(e.find("the time is not a finite number"), std::string::npos) << e;
  e = f.resume_error(f.patched("position.bin", array_at(0, n) + 8, std::nan("")));
  EXPECT_NE(e.find("position must be finite"), std::string::npos) << e;
}

}  // namespace
}  // namespace cascade
