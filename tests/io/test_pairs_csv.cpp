#include <gtest/gtest.h>

#include <sstream>
#include <vector>

#include "cascade/io/pairs_csv.hpp"

namespace cascade {
namespace {

TEST(PairsCsv, HeaderThenOneLinePerPair) {
  std::ostringstream out;
  const std::vector<IdPair> pairs = {{0, 1}, {0, 4294967294u}, {7, 12}};
  write_pairs_csv(out, pairs);
  EXPECT_EQ(out.str(), "i,j\n0,1\n0,4294967294\n7,12\n");
  std::ostringstream empty;
  write_pairs_csv(empty, std::vector<IdPair>{});
  EXPECT_EQ(empty.str(), "i,j\n");
}

TEST(PairsCsv, ManyPairsSpanSeveralBlocks) {
  std::vector<IdPair> pairs;
  for (std::uint32_t i = 0; i < 50000; ++i) pairs.emplace_back(i, i + 1);
  std::ostringstream out;
  write_pairs_csv(out, pairs);
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "i,j");
  std::uint32_t k = 0;
  while (std::getline(in, line)) {
    ASSERT_EQ(line, std::to_string(k) + "," + std::to_string(k + 1));
    ++k;
  }
  EXPECT_EQ(k, 50000u);
}

}  // namespace
}  // namespace cascade
