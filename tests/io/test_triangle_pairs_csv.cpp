// Triangle pairs as CSV (cascade bench narrowphase --pairs / --dump).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cascade/core/error.hpp"
#include "cascade/io/triangle_pairs_csv.hpp"

namespace cascade {
namespace {

TEST(TrianglePairsCsv, ReadsWithAndWithoutHeader) {
  const std::string header = "p1x,p1y,p1z,p2x,p2y,p2z,p3x,p3y,p3z,q1x,q1y,q1z,q2x,q2y,q2z,q3x,q3y,q3z\n";
  const std::string row = "0,0,0,1,0,0,0,1,0,0,0,1,1,0,1,0,1,+1\n";
  for (const std::string& text : {header + row + row, row + row}) {
    const TrianglePairSet s = parse_triangle_pairs_csv(text, "p.csv");
    ASSERT_EQ(s.size(), 2u);
    EXPECT_EQ(s.a.get(1).v[1][0], 1.0);
    EXPECT_EQ(s.b.get(0).v[2][2], 1.0);
  }
}

TEST(TrianglePairsCsv, ErrorsNameTheLineAndColumn) {
  auto error_of = [](const std::string& text) {
    try {
      (void)parse_triangle_pairs_csv(text, "p.csv");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("0,0,0,1,0,0,0,1,0,0,0,1,1,0,1,0,1\n").find("p.csv:1: expected 18 columns"), std::string::npos);
  EXPECT_NE(error_of("0,0,0,1,0,0,0,1,0,0,0,1,1,0,1,0,1,1\n0,0,0,1,0,0,0,1,0,0,0,1,1,0,1,0,x,1\n")
                .find("p.csv:2: column q3y: 'x' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of("0,0,0,1,0,0,0,1,0,0,0,1,1,0,1,0,1,nan\n").find("not a finite number"), std::string::npos);
  EXPECT_NE(error_of("").find("no triangle pairs"), std::string::npos);
}

TEST(TrianglePairsCsv, DumpWritesFullPrecision) {
  narrowphase::DistanceSoA d;
  d.resize(1);
  d.distance[0] = 0.1, d.px[0] = 1.0 / 3, d.py[0] = 0, d.pz[0] = 0, d.qx[0] = 0, d.qy[0] = 0, d.qz[0] = 2;
  const auto path = (std::filesystem::temp_directory_path() / "cascade_dump_test.csv").string();
  write_distances_csv(path, d, 1);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "dist,px,py,pz,qx,qy,qz\n0.10000000000000001,0.33333333333333331,0,0,0,0,2\n");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace cascade
