#include <gtest/gtest.h>

#include <string>

#include "cascade/core/error.hpp"
#include "cascade/io/points_csv.hpp"

namespace cascade {
namespace {

// The message of the error that parsing `text` throws ("" if it parses).
std::string error_of(const std::string& text) {
  try {
    (void)parse_points_csv(text, "pts.csv");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PointsCsv, ReadsXyzAndXyzr) {
  const PointSet p = parse_points_csv("x,y,z\n1,2,3\n-4.5,5e-3,+6\n", "a.csv");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_FALSE(p.has_radius());
  EXPECT_EQ(p.x[1], -4.5);
  EXPECT_EQ(p.y[1], 5e-3);
  EXPECT_EQ(p.z[1], 6.0);
  const PointSet q = parse_points_csv("x,y,z,r\n0,0,0,0.5\n1,1,1,0\n", "b.csv");
  ASSERT_EQ(q.size(), 2u);
  EXPECT_TRUE(q.has_radius());
  EXPECT_EQ(q.r[0], 0.5);
  EXPECT_EQ(q.r[1], 0.0);
}

TEST(PointsCsv, ToleratesCrlfSpacesBomAndTrailingBlankLines) {
  const PointSet p = parse_points_csv("\xEF\xBB\xBFx, y ,z\r\n 1 , 2,3\r\n4,5,6\r\n\r\n\n", "c.csv");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.x[0], 1.0);
  EXPECT_EQ(p.z[1], 6.0);
  EXPECT_EQ(parse_points_csv("x,y,z\n1,2,3", "no-final-newline.csv").size(), 1u);
}

TEST(PointsCsv, ErrorsNameTheFileAndLine) {
  EXPECT_EQ(error_of("").rfind("pts.csv:1: empty file", 0), 0u) << error_of("");
  EXPECT_NE(error_of("a,b,c\n1,2,3\n").find("pts.csv:1: expected the header"), std::string::npos);
  EXPECT_NE(error_of("x,y\n1,2\n").find("pts.csv:1:"), std::string::npos);
  EXPECT_NE(error_of("x,y,z,w\n1,2,3,4\n").find("pts.csv:1:"), std::string::npos);
  EXPECT_NE(error_of("x,y,z\n").find("pts.csv:1: no points"), std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,2,3\n1,2\n").find("pts.csv:3: expected 3 columns"), std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,2,3,4\n").find("pts.csv:2: expected 3 columns"), std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,,3\n").find("pts.csv:2: column y: missing value"), std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,2,abc\n").find("pts.csv:2: column z: 'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,2,3x\n").find("pts.csv:2: column z"), std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,nan,3\n").find("pts.csv:2: column y: 'nan' is not a finite"),
            std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,2,3\ninf,2,3\n").find("pts.csv:3: column x"), std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,2,1e999\n").find("pts.csv:2: column z"), std::string::npos);
  EXPECT_NE(error_of("x,y,z,r\n1,2,3,-0.5\n").find("pts.csv:2: column r: negative radius"),
            std::string::npos);
  EXPECT_NE(error_of("x,y,z\n1,2,3\n\n4,5,6\n").find("pts.csv:3: blank line"), std::string::npos);
}

TEST(PointsCsv, MissingFileIsAClearError) {
  try {
    (void)read_points_csv("/nonexistent/points.csv");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/points.csv: cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace cascade
