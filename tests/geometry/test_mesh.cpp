// Meshes: generators, the closed-mesh check (each defect named), mass properties against
// analytic solids, principal axes, the convex hull, STL and OBJ files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"
#include "cascade/geometry/mesh.hpp"
#include "cascade/geometry/shapes.hpp"

namespace cascade::geometry {
namespace {

std::string error_of(const TriangleMesh& m) {
  try {
    validate_closed_mesh(m, "shape.stl");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MassProperties, BoxMatchesTheAnalyticSolid) {
  const TriangleMesh b = box({0.5, 1.0, 2.0});
  ASSERT_EQ(error_of(b), "");
  const MassProperties mp = mass_properties(b);
  const double m = 1.0 * 2.0 * 4.0;
  EXPECT_NEAR(mp.volume, m, 1e-12);
  for (double c : mp.centroid) EXPECT_NEAR(c, 0.0, 1e-12);
  EXPECT_NEAR(mp.inertia[0][0], m * (1.0 + 4.0) / 3, 1e-12);
  EXPECT_NEAR(mp.inertia[1][1], m * (0.25 + 4.0) / 3, 1e-12);
  EXPECT_NEAR(mp.inertia[2][2], m * (0.25 + 1.0) / 3, 1e-12);
  EXPECT_NEAR(mp.inertia[0][1], 0.0, 1e-12);
}

TEST(MassProperties, AMovedRotatedBoxHasTheSamePrincipalMomentsAndItsAxes) {
  TriangleMesh b = box({0.5, 1.0, 2.0});
  const double c = std::cos(0.3), s = std::sin(0.3);  // rotation about z by 0.3, then a shift
  for (Vec3& v : b.vertices) v = {c * v[0] - s * v[1] + 10, s * v[0] + c * v[1] - 3, v[2] + 1e3};
  const MassProperties mp = mass_properties(b);
  EXPECT_NEAR(mp.centroid[0], 10, 1e-9);
  EXPECT_NEAR(mp.centroid[2], 1e3, 1e-9);
  const double m = 8.0;
  EXPECT_NEAR(mp.principal_moments[0], m * 1.25 / 3, 1e-9);  // about the long (z) axis
  EXPECT_NEAR(mp.principal_moments[1], m * 4.25 / 3, 1e-9);
  EXPECT_NEAR(mp.principal_moments[2], m * 5.00 / 3, 1e-9);
  // The axis of the largest moment is the rotated x axis (cos 0.3, sin 0.3, 0) up to sign.
  EXPECT_NEAR(std::abs(mp.principal_axes[0][2] * c + mp.principal_axes[1][2] * s), 1.0, 1e-9);
  const TriangleMesh body = to_body_frame(b, mp);
  const MassProperties bp = mass_properties(body);
  for (double x : bp.centroid) EXPECT_NEAR(x, 0.0, 1e-9);
  EXPECT_NEAR(bp.inertia[0][1], 0.0, 1e-9);
  EXPECT_NEAR(bp.inertia[0][0], mp.principal_moments[0], 1e-9);
}

TEST(MassProperties, FineIcosphereApproachesTheBall) {
  const TriangleMesh s = icosphere(4, 2.0);
  EXPECT_EQ(s.triangles.size(), 20u * 256u);
  ASSERT_EQ(error_of(s), "");
  const MassProperties mp = mass_properties(s);
  const double v = 4.0 / 3.0 * std::numbers::pi * 8.0;
  EXPECT_NEAR(mp.volume / v, 1.0, 3e-3);  // an inscribed polyhedron: slightly smaller
  EXPECT_NEAR(mp.principal_moments[0] / (0.4 * mp.volume * 4.0), 1.0, 5e-3);
  EXPECT_NEAR(mp.principal_moments[2] / mp.principal_moments[0], 1.0, 1e-3);
}

TEST(SymmetricEigen, ReconstructsRandomMatrices) {
  Random rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    Mat3 a{};
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) a[i][j] = a[j][i] = rng.uniform(-1, 1);
    Vec3 w;
    Mat3 v;
    symmetric_eigen(a, w, v);
    EXPECT_LE(w[0], w[1]);
    EXPECT_LE(w[1], w[2]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double r = 0;
        for (int k = 0; k < 3; ++k) r += v[i][k] * w[k] * v[j][k];
        EXPECT_NEAR(r, a[i][j], 1e-12);
      }
  }
}

TEST(ValidateClosedMesh, NamesTheOffendingTriangle) {
  TriangleMesh open = box({1, 1, 1});
  open.triangles.pop_back();
  EXPECT_NE(error_of(open).find("not closed"), std::string::npos) << error_of(open);
  EXPECT_NE(error_of(open).find("shape.stl: triangle"), std::string::npos);

  TriangleMesh flipped = box({1, 1, 1});
  std::swap(flipped.triangles[5][1], flipped.triangles[5][2]);
  EXPECT_NE(error_of(flipped).find("inverted"), std::string::npos) << error_of(flipped);
  EXPECT_NE(error_of(flipped).find("triangle 5"), std::string::npos) << error_of(flipped);

  TriangleMesh inside_out = box({1, 1, 1});
  for (auto& t : inside_out.triangles) std::swap(t[1], t[2]);
  EXPECT_NE(error_of(inside_out).find("inside out"), std::string::npos) << error_of(inside_out);

  TriangleMesh degenerate = box({1, 1, 1});
  degenerate.vertices[1] = degenerate.vertices[0];  // triangle {0, 2, 1} collapses
  EXPECT_NE(error_of(degenerate).find("degenerate"), std::string::npos) << error_of(degenerate);

  TriangleMesh bad_index = box({1, 1, 1});
  bad_index.triangles[2][0] = 99;
  EXPECT_NE(error_of(bad_index).find("triangle 2 uses vertex 99"), std::string::npos) << error_of(bad_index);
  EXPECT_NE(error_of(TriangleMesh{}).find("no triangles"), std::string::npos);
}

TEST(ConvexHull, EnclosesEveryPointAndIsClosed) {
  Random rng(9);
  std::vector<Vec3> pts(300);
  for (Vec3& p : pts) p = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
  const TriangleMesh h = convex_hull(pts);
  ASSERT_EQ(error_of(h), "");
  for (const auto& t : h.triangles) {
    const Vec3 &a = h.vertices[t[0]], &b = h.vertices[t[1]], &c = h.vertices[t[2]];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (const Vec3& p : pts)
      ASSERT_LE(n[0] * (p[0] - a[0]) + n[1] * (p[1] - a[1]) + n[2] * (p[2] - a[2]), 1e-12);
  }
  EXPECT_THROW(convex_hull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}), Error);
}

TEST(Granulate, IsAClosedConvexRockOfTheRequestedSize) {
  for (int points : {12, 22, 60}) {
    const TriangleMesh g = granulate(points, 0.5, 42);
    ASSERT_EQ(error_of(g), "") << points;
    EXPECT_LE(g.triangles.size(), static_cast<std::size_t>(2 * points - 4));
    EXPECT_GE(g.triangles.size(), static_cast<std::size_t>(points));  // most points on the hull
    for (const Vec3& v : g.vertices) {
      const double r = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      EXPECT_GE(r, 0.75 * 0.5 - 1e-12);
      EXPECT_LE(r, 0.5 + 1e-12);
    }
  }
  const TriangleMesh a = granulate(20, 1, 5), b = granulate(20, 1, 5);
  EXPECT_EQ(a.vertices, b.vertices) << "seeded: the same rock every time";
}

class MeshFiles : public ::testing::Test {
 protected:
  // One folder per test: ctest runs the tests of this fixture side by side, and each removes its own.
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              (std::string("cascade_test_mesh_files_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::string write(const std::string& name, const std::string& content) {
    const auto p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
};

TEST_F(MeshFiles, AsciiAndBinaryStlOfABoxReadBackClosed) {
  const TriangleMesh b = box({1, 2, 3});
  std::string ascii = "solid box\n";
  std::string binary(80, ' ');
  const auto count = static_cast<std::uint32_t>(b.triangles.size());
  binary.append(reinterpret_cast<const char*>(&count), 4);
  for (const auto& t : b.triangles) {
    ascii += "  facet normal 0 0 0\n    outer loop\n";
    binary.append(12, '\0');
    for (std::uint32_t i : t) {
      const Vec3& v = b.vertices[i];
      ascii += "      vertex " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
      const float f[3] = {float(v[0]), float(v[1]), float(v[2])};
      binary.append(reinterpret_cast<const char*>(f), 12);
    }
    ascii += "    endloop\n  endfacet\n";
    binary.append(2, '\0');
  }
  ascii += "endsolid box\n";
  for (const std::string& path : {write("a.stl", ascii), write("b.STL", binary)}) {
    const TriangleMesh m = read_mesh(path);
    EXPECT_EQ(m.vertices.size(), 8u) << path;
    EXPECT_EQ(m.triangles.size(), 12u);
    EXPECT_NO_THROW(validate_closed_mesh(m, path));
    EXPECT_NEAR(mass_properties(m).volume, 48.0, 1e-9);
  }
}

TEST_F(MeshFiles, MalformedFilesNameTheFileAndLine) {
  const std::string bad = write("bad.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 1 2\n");
  try {
    (void)read_mesh(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.stl:4:"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)read_mesh(write("junk.stl", "not an stl")), Error);
  EXPECT_THROW((void)read_mesh(write("shape.ply", "ply")), Error);
  EXPECT_THROW((void)read_mesh((dir / "missing.obj").string()), Error);
}

TEST_F(MeshFiles, ObjTetrahedron) {
  const std::string p = write("t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n");
  const TriangleMesh m = read_mesh(p);
  EXPECT_EQ(m.triangles.size(), 4u);
  EXPECT_NO_THROW(validate_closed_mesh(m, p));
  EXPECT_NEAR(mass_properties(m).volume, 1.0 / 6.0, 1e-15);
}

}  // namespace
}  // namespace cascade::geometry
