// The `cascade` command end to end: runs the built binary and checks its output and errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "cascade/core/random.hpp"
#include "support/brute_force.hpp"
#include "support/command.hpp"

namespace {

using cascade::testing::CommandResult;
using cascade::testing::run;
using cascade::testing::scratch;
using cascade::testing::write;

TEST(Cli, NeighborsWritesSortedPairsEqualToBruteForce) {
  cascade::Random rng(5);
  std::ostringstream csv;
  csv << "x,y,z\n";
  std::vector<double> x, y, z;
  for (int i = 0; i < 700; ++i) {
    x.push_back(rng.uniform(0, 6));
    y.push_back(rng.uniform(0, 6));
    z.push_back(rng.uniform(0, 6));
    char line[128];
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g\n", x.back(), y.back(), z.back());
    csv << line;
  }
  const auto points = write("points.csv", csv.str());
  const auto out = scratch("pairs.csv");
  const CommandResult r = run("neighbors " + points.string() + " --radius 0.7 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ostringstream expected;
  expected << "i,j\n";
  for (const auto& [i, j] : cascade::testing::brute_force_pairs(x, y, z, 0.7)) expected << i << "," << j << "\n";
  std::ifstream in(out);
  std::stringstream got;
  got << in.rdbuf();
  EXPECT_EQ(got.str(), expected.str());

  // The same pairs on standard output.
  const CommandResult to_stdout = run("neighbors " + points.string() + " --radius 0.7");
  ASSERT_EQ(to_stdout.status, 0);
  EXPECT_EQ(to_stdout.output, expected.str());
}

TEST(Cli, NeighborsWithRadiiMarginAndPeriodic) {
  const auto points = write("radii.csv", "x,y,z,r\n0.1,0.5,0.5,0.11\n0.9,0.5,0.5,0.11\n0.5,0.5,0.5,0.05\n");
  // Open space: 0-2 and 1-2 are 0.4 apart (<= 0.11+0.05+0.3); 0-1 are 0.8 apart.
  CommandResult r = run("neighbors " + points.string() + " --margin 0.3");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, "i,j\n0,2\n1,2\n");
  // Periodic cube of side 1: 0 and 1 are 0.2 apart through the boundary.
  r = run("neighbors " + points.string() + " --periodic 1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, "i,j\n0,1\n");
  // The multilevel broad phase finds the same pairs.
  r = run("neighbors " + points.string() + " --margin 0.3 --method multilevel");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, "i,j\n0,2\n1,2\n");
  r = run("neighbors " + points.string() + " --method octree");
  EXPECT_NE(r.status, 0);
}

TEST(Cli, BadInputGivesAClearErrorNamingTheLine) {
  const auto bad = write("bad.csv", "x,y,z\n1,2,3\n4,oops,6\n");
  CommandResult r = run("neighbors " + bad.string() + " --radius 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad.csv:3: column y: 'oops' is not a number"), std::string::npos) << r.output;

  const auto nan = write("nan.csv", "x,y,z\nnan,2,3\n");
  r = run("neighbors " + nan.string() + " --radius 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("nan.csv:2:"), std::string::npos) << r.output;

  const auto empty = write("empty.csv", "");
  r = run("neighbors " + empty.string() + " --radius 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("empty.csv:1: empty file"), std::string::npos) << r.output;

  const auto missing = write("missing.csv", "x,y\n1,2\n");
  r = run("neighbors " + missing.string() + " --radius 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing.csv:1: expected the header"), std::string::npos) << r.output;

  const auto good = write("good.csv", "x,y,z\n1,2,3\n");
  r = run("neighbors " + good.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--radius"), std::string::npos) << r.output;
  r = run("neighbors " + good.string() + " --radius -1");
  EXPECT_NE(r.status, 0);
  r = run("neighbors " + good.string() + " --radius 3 --periodic 4");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("half the periodic length"), std::string::npos) << r.output;
}

TEST(Cli, BenchGridJsonHasTheContractKeysAndAgreeingPeers) {
  const CommandResult r = run("bench grid --n 3000 --repeat 1 --threads 2 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* key : {"\"n\": 3000", "\"threads\": 2", "\"pairs\":", "\"build_s\":", "\"pairs_s\":",
                          "\"bytes_per_particle\":", "\"peers\":", "\"brute_force\":", "\"query_s\":",
                          "\"pairs_agree\": true"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
#if CASCADE_HAVE_NANOFLANN
  EXPECT_NE(r.output.find("\"nanoflann\":"), std::string::npos);
  EXPECT_NE(r.output.find("\"nanoflann_sorted\":"), std::string::npos);
#endif
}

TEST(Cli, BenchGridPolydisperseReportsBroadPhaseAndCandidates) {
  for (const char* broadphase : {"uniform", "multilevel"}) {
    const CommandResult r = run(std::string("bench grid --distribution polydisperse --ratio 20 --n 3000 --repeat 1 --json --broadphase ") + broadphase);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(std::string("\"broadphase\": \"") + broadphase + "\""), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"candidates\":"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"brute_force\":"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"pairs_agree\": true"), std::string::npos) << r.output;
  }
}

TEST(Cli, BenchGridMoversTimesTheRepairAgainstTheFullSort) {
  const CommandResult r = run("bench grid --n 5000 --repeat 1 --no-peers --movers 0.01 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* key : {"\"movers\":", "\"repair_s\":", "\"full_sort_s\":"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
}

TEST(Cli, BenchNarrowphaseAndMeshJsonHaveTheContractKeys) {
  const CommandResult r = run("bench narrowphase --n 2000 --repeat 1 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* key : {"\"pairs\": 2000", "\"fcl_pairs_per_s\":", "\"methods\": [", "\"method\": \"hybrid-batch\"",
                          "\"simd\": true", "\"seconds\":", "\"pairs_per_s\":", "\"mflops\":", "\"miss_rate\": 0,",
                          "\"max_abs_error\":"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
  const CommandResult m = run("bench mesh --n 40 --steps 5 --settle 5 --json");
  ASSERT_EQ(m.status, 0) << m.output;
  for (const char* key : {"\"n\": 40", "\"particle_steps_per_s\":", "\"broad_phase_s\":", "\"pre_check_s\":",
                          "\"triangles_s\":", "\"contacts\":"})
    EXPECT_NE(m.output.find(key), std::string::npos) << key << " in " << m.output;
  EXPECT_NE(run("bench narrowphase --pairs /nonexistent.csv").status, 0);
}

TEST(Cli, BenchDemJsonHasTheContractKeysForBothBroadPhases) {
  std::string contacts[2];
  int k = 0;
  for (const char* broadphase : {"uniform", "multilevel"}) {
    const CommandResult r = run(std::string("bench dem --n 4000 --steps 20 --settle 20 --ratio 4 --json --broadphase ") + broadphase);
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* key : {"\"n\":", "\"steps\": 20", "\"threads\":", "\"seconds\":", "\"particle_steps_per_s\":",
                            "\"contacts\":", "\"bytes_per_particle\":", "\"ratio\": 4"})
      EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
    EXPECT_NE(r.output.find(std::string("\"broadphase\": \"") + broadphase), std::string::npos) << r.output;
    const auto at = r.output.find("\"contacts\":");
    contacts[k++] = r.output.substr(at, r.output.find(',', at) - at);
  }
  EXPECT_EQ(contacts[0], contacts[1]) << "the broad phases should give the same contacts";
}

TEST(Cli, NoArgumentsPrintsHelpAndUnknownOptionsFail) {
  CommandResult r = run("");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("neighbors"), std::string::npos);
  r = run("neighbors --no-such-flag x.csv");
  EXPECT_NE(r.status, 0);
}

}  // namespace
