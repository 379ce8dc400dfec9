// BoxBins against brute force: every box that contains a point is listed by the point's cell,
// for boxes from tiny to spanning everything, flat ones, and a cell cap that forces larger
// cells; lists ascend; points outside every cell get none.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cascade/core/random.hpp"
#include "cascade/grid/box_bins.hpp"

namespace cascade {
namespace {

struct Boxes {
  std::vector<double> lx, ly, lz, hx, hy, hz;
  void add(double x0, double y0, double z0, double x1, double y1, double z1) {
    lx.push_back(x0), ly.push_back(y0), lz.push_back(z0), hx.push_back(x1), hy.push_back(y1), hz.push_back(z1);
  }
  [[nodiscard]] bool contains(std::size_t i, double x, double y, double z) const {
    return lx[i] <= x && x <= hx[i] && ly[i] <= y && y <= hy[i] && lz[i] <= z && z <= hz[i];
  }
};

Boxes random_boxes(std::uint64_t seed) {
  Random rng(seed);
  Boxes b;
  for (int i = 0; i < 400; ++i) {
    const double size = std::pow(10.0, rng.uniform(-3, 0));  // 1 mm to 1 m on a 1 m domain
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = rng.uniform(-0.5, 0.5);
      hi[a] = lo[a] + (i % 5 == 0 && a == 2 ? 0.0 : size * rng.uniform());  // every fifth flat in z
    }
    b.add(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
  }
  return b;
}

void expect_complete(const Boxes& b, const BoxBins& bins, std::uint64_t seed) {
  Random rng(seed);
  for (int k = 0; k < 4000; ++k) {
    double x = rng.uniform(-0.7, 1.7), y = rng.uniform(-0.7, 1.7), z = rng.uniform(-0.7, 1.7);
    if (k % 4 == 0) {  // on a box's face or corner
      const std::size_t i = static_cast<std::size_t>(k / 4) % b.lx.size();
      x = b.lx[i], y = b.hy[i], z = b.lz[i];
    }
    const auto listed = bins.at(x, y, z);
    EXPECT_TRUE(std::is_sorted(listed.begin(), listed.end()));
    for (std::size_t i = 0; i < b.lx.size(); ++i)
      if (b.contains(i, x, y, z)) {
        EXPECT_TRUE(std::binary_search(listed.begin(), listed.end(), static_cast<std::uint32_t>(i)))
            << "box " << i << " holds (" << x << ", " << y << ", " << z << ")";
      }
  }
}

TEST(BoxBins, EveryBoxHoldingAPointIsInItsCell) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Boxes b = random_boxes(seed);
    BoxBins bins;
    bins.build(b.lx, b.ly, b.lz, b.hx, b.hy, b.hz, 0.02);
    EXPECT_GE(bins.cell_edge(), 0.02);
    expect_complete(b, bins, seed + 10);
  }
}

TEST(BoxBins, ACellCapGrowsTheCellsAndStaysComplete) {
  const Boxes b = random_boxes(4);
  BoxBins bins;
  bins.build(b.lx, b.ly, b.lz, b.hx, b.hy, b.hz, 1e-4, 1000);
  EXPECT_LE(bins.cell_count(), 1000u);
  EXPECT_GT(bins.cell_edge(), 1e-4);
  expect_complete(b, bins, 5);
}

TEST(BoxBins, PointsOutsideGetNothingAndNonFiniteBoxesAreLeftOut) {
  Boxes b;
  b.add(0, 0, 0, 1, 1, 1);
  b.add(std::nan(""), 0, 0, 1, 1, 1);
  BoxBins bins;
  bins.build(b.lx, b.ly, b.lz, b.hx, b.hy, b.hz, 0.25);
  EXPECT_TRUE(bins.at(-0.5, 0.5, 0.5).empty());
  EXPECT_TRUE(bins.at(0.5, 0.5, std::nan("")).empty());
  ASSERT_EQ(bins.at(0.5, 0.5, 0.5).size(), 1u);
  EXPECT_EQ(bins.at(1.0, 1.0, 1.0)[0], 0u);
  EXPECT_EQ(bins.entries(), 125u);  // 5 x 5 x 5 cells: [0, 1] over cells of 0.25 (the far faces in a fifth)
  Boxes none;
  bins.build(none.lx, none.ly, none.lz, none.hx, none.hy, none.hz, 0.25);
  EXPECT_TRUE(bins.at(0, 0, 0).empty());
}

}  // namespace
}  // namespace cascade
