// A random packing built tile by tile (generators.hpp, TiledPackingDef): every tile's spheres
// depend only on the seed, its index and the spheres of the neighbours filled before it, so a
// process that fills only the tiles of its box — and receives its neighbours' after each round
// — holds the spheres one process places there, with the same places.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "cascade/core/checked.hpp"
#include "cascade/dem/generators.hpp"

namespace cascade {

namespace {

constexpr std::uint64_t kMaxTiles = 50'000'000;
constexpr std::uint64_t kMaxBins = 50'000'000;
constexpr double kSpheresPerTile = 256;
// Each tile is filled in four passes (a quarter of its count each, every pass in the eight
// rounds), so that no tile is filled whole against neighbours still empty: the last spheres of
// a tile find as much room as a whole packing leaves (solid fractions to about 0.3).
constexpr int kPasses = 4;

// A tile's own random stream: a SplitMix64 seed far from every other tile's.
std::uint64_t tile_seed(std::uint64_t seed, std::uint64_t tile) {
  Random mix(seed ^ (0xD6E8FEB86659FD93ull * (tile + 1)));
  return mix.next();
}

// The spheres one process knows, binned by a lattice of cells one largest diameter wide
// anchored at the region's corner, over the bins its tiles' candidates can look at (others'
// spheres outside it can touch none of them).
class Bins {
 public:
  Bins(const Vec3& anchor, double cell, const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi)
      : anchor_(anchor), cell_(cell), lo_(lo) {
    for (int a = 0; a < 3; ++a) dims_[a] = static_cast<std::uint64_t>(hi[a] - lo[a] + 1);
    const auto n = checked_product({dims_[0], dims_[1], dims_[2]}, kMaxBins);
    if (!n) throw GenerateError("", "the region is too large for random placement at this radius");
    head_.assign(*n, kNone), count_.assign(*n, 0);
  }
  // The bin of coordinate x (one far outside any bin range clamped, not cast past 64 bits).
  [[nodiscard]] static std::int64_t index_of(double x, double anchor, double cell) {
    constexpr double kFar = 4.0e18;
    const double b = std::floor((x - anchor) / cell);
    return static_cast<std::int64_t>(b > -kFar ? (b < kFar ? b : kFar) : -kFar);  // NaN: -kFar
  }
  [[nodiscard]] std::int64_t index(double x, int a) const { return index_of(x, anchor_[a], cell_); }
  void add(const Vec3& x, double r) {
    std::int64_t b[3];
    for (int a = 0; a < 3; ++a) b[a] = index(x[a], a);
    const auto at = slot(b);
    if (!at) return;
    x_.push_back(x), r_.push_back(r), next_.push_back(head_[*at]);
    head_[*at] = static_cast<std::uint32_t>(x_.size() - 1);
    ++count_[*at];
  }
  // Whether a sphere at x of radius r overlaps none binned; `tests` grows by the spheres of the
  // 27 bins around it, all of them (a count that does not depend on the order they came in).
  [[nodiscard]] bool clear(const Vec3& x, double r, std::uint64_t& tests) const {
    std::int64_t c[3];
    for (int a = 0; a < 3; ++a) c[a] = index(x[a], a);
    bool fits = true;
    for (std::int64_t k = c[2] - 1; k <= c[2] + 1; ++k)
      for (std::int64_t j = c[1] - 1; j <= c[1] + 1; ++j)
        for (std::int64_t i = c[0] - 1; i <= c[0] + 1; ++i) {
          const std::int64_t b[3] = {i, j, k};
          const auto at = slot(b);
          if (!at) continue;
          tests += count_[*at];
          for (std::uint32_t q = head_[*at]; fits && q != kNone; q = next_[q]) {
            const double dx = x_[q][0] - x[0], dy = x_[q][1] - x[1], dz = x_[q][2] - x[2], reach = r_[q] + r;
            fits = !(dx * dx + dy * dy + dz * dz < reach * reach);
          }
        }
    return fits;
  }

 private:
  static constexpr std::uint32_t kNone = 0xFFFFFFFFu;
  [[nodiscard]] std::optional<std::size_t> slot(const std::int64_t* b) const {
    std::size_t at = 0, stride = 1;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t i = b[a] - lo_[a];
      if (i < 0 || static_cast<std::uint64_t>(i) >= dims_[a]) return std::nullopt;
      at += static_cast<std::size_t>(i) * stride, stride *= dims_[a];
    }
    return at;
  }
  Vec3 anchor_;
  double cell_;
  std::array<std::int64_t, 3> lo_;
  std::array<std::uint64_t, 3> dims_{};
  std::vector<std::uint32_t> head_, count_, next_;
  std::vector<Vec3> x_;
  std::vector<double> r_;
};

}  // namespace

TiledSpheres generate_tiled_packing(const TiledPackingDef& def, const ExistingSpheres& existing, const TileShare* share) {
  const std::uint64_t wanted = def.count;
  if (wanted > kMaxGenerated)
    throw GenerateError("count", "count " + std::to_string(wanted) + " is above the limit of 10^8 particles");
  const Vec3 lo = def.region.min, hi = def.region.max;
  const double largest = std::max(def.radius.max, def.radius_bound);
  for (int a = 0; a < 3; ++a)
    if (hi[a] - lo[a] < 2.0 * def.radius.min) throw GenerateError("", "the region is smaller than one particle");
  // Tiles: equal, at least a largest diameter wide (only neighbours can touch), about 256 spheres.
  const double volume = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
  const double edge = std::max(2.0 * largest, std::cbrt(kSpheresPerTile * volume / double(std::max<std::uint64_t>(wanted, 1))));
  std::uint64_t n[3];
  double width[3];
  for (int a = 0; a < 3; ++a) {
    const auto along = count_from_double((hi[a] - lo[a]) / edge, kMaxTiles);
    if (!along) throw GenerateError("", "the region is too large for random placement at this radius");
    n[a] = std::max<std::uint64_t>(1, *along);
    width[a] = (hi[a] - lo[a]) / double(n[a]);
  }
  const auto tiles = checked_product({n[0], n[1], n[2]}, kMaxTiles);
  if (!tiles) throw GenerateError("", "the region is too large for random placement at this radius");
  const std::uint64_t K = *tiles;
  auto tile_lo = [&](std::uint64_t i, int a) { return lo[a] + width[a] * double(i); };
  auto tile_hi = [&](std::uint64_t i, int a) { return i + 1 == n[a] ? hi[a] : lo[a] + width[a] * double(i + 1); };
  // Each tile's share of the count goes with the room its centres have (the region's faces keep
  // them a mean radius in), in whole 1/1024ths of a tile's width per axis: integer weights, so
  // that the places every process computes are the same and add up to the count exactly.
  __extension__ typedef unsigned __int128 Wide;  // (GCC and Clang; the products pass 64 bits)
  const double inset = 0.5 * (def.radius.min + def.radius.max);
  std::array<std::vector<std::uint64_t>, 3> cumulative;  // per axis: the weights of the tiles before
  for (int a = 0; a < 3; ++a) {
    cumulative[a].assign(n[a] + 1, 0);
    for (std::uint64_t i = 0; i < n[a]; ++i) {
      const double room = std::min(tile_hi(i, a), hi[a] - inset) - std::max(tile_lo(i, a), lo[a] + inset);
      cumulative[a][i + 1] = cumulative[a][i] + static_cast<std::uint64_t>(std::lround(std::max(0.0, room) / width[a] * 1024));
    }
  }
  Wide total = Wide(cumulative[0][n[0]]) * cumulative[1][n[1]] * cumulative[2][n[2]];
  if (total == 0) {  // no room at the mean radius (a region barely one particle wide): equal shares
    for (int a = 0; a < 3; ++a)
      for (std::uint64_t i = 0; i <= n[a]; ++i) cumulative[a][i] = i;
    total = Wide(n[0]) * n[1] * n[2];
  }
  Random offset_rng(def.seed);
  const Wide U = std::min(total - 1, static_cast<Wide>(offset_rng.uniform() * static_cast<double>(total)));
  // The weight of the tiles before tile t (x fastest), and floor((that N + U) / total): t's first place.
  auto first_place = [&](std::uint64_t t) {
    if (t == K) return wanted;
    const std::uint64_t i = t % n[0], j = (t / n[0]) % n[1], k = t / (n[0] * n[1]);
    const std::uint64_t wx = cumulative[0][n[0]], wy = cumulative[1][n[1]];
    const std::uint64_t lz = cumulative[2][k + 1] - cumulative[2][k], ly = cumulative[1][j + 1] - cumulative[1][j];
    const Wide before = Wide(cumulative[2][k]) * wy * wx + Wide(lz) * cumulative[1][j] * wx + Wide(lz) * ly * cumulative[0][i];
    return static_cast<std::uint64_t>((before * wanted + U) / total);
  };
  // The tiles filled here, and the bins their candidates look at: a cell's neighbours.
  std::vector<std::uint64_t> mine;
  std::array<std::int64_t, 3> bin_lo{}, bin_hi{};
  bool any = false;
  const double cell = 2.0 * largest;
  for (int a = 0; a < 3; ++a)  // (each process's bins are bounded again when they are made)
    if (!count_from_double((hi[a] - lo[a]) / cell, kMaxBins))
      throw GenerateError("", "the region is too large for random placement at this radius");
  auto bin = [&](double x, int a) { return Bins::index_of(x, lo[a], cell); };
  for (std::uint64_t t = 0; t < K; ++t) {
    const std::uint64_t idx[3] = {t % n[0], (t / n[0]) % n[1], t / (n[0] * n[1])};
    if (share && share->exchange) {
      Vec3 centre;
      for (int a = 0; a < 3; ++a) centre[a] = 0.5 * (tile_lo(idx[a], a) + tile_hi(idx[a], a));
      if (!share->fills(centre)) continue;
    }
    if (first_place(t + 1) == first_place(t)) continue;  // an empty tile
    mine.push_back(t);
    for (int a = 0; a < 3; ++a) {
      const std::int64_t b0 = bin(tile_lo(idx[a], a), a) - 1, b1 = bin(tile_hi(idx[a], a), a) + 1;
      bin_lo[a] = any ? std::min(bin_lo[a], b0) : b0, bin_hi[a] = any ? std::max(bin_hi[a], b1) : b1;
    }
    any = true;
  }
  // The others' spheres within reach of this process's tiles' bins (a tile reaches half its width
  // past the box that holds its centre, the bins two cells further).
  const double reach = (std::max({width[0], width[1], width[2]}) + 2.0 * cell) * (1 + 1e-9);
  const bool exchanging = share && share->exchange;
  std::optional<Bins> bins;
  if (any) bins.emplace(lo, cell, bin_lo, bin_hi);
  auto take = [&](std::span<const double> rows, std::size_t fields) {
    if (!bins) return;
    for (std::size_t q = 0; q + fields <= rows.size(); q += fields) bins->add({rows[q], rows[q + 1], rows[q + 2]}, rows[q + 3]);
  };
  for (std::size_t q = 0; q < existing.x.size(); ++q)
    if (bins) bins->add({existing.x[q], existing.y[q], existing.z[q]}, existing.radius[q]);
  if (exchanging) {
    std::vector<double> rows;
    rows.reserve(4 * existing.x.size());
    for (std::size_t q = 0; q < existing.x.size(); ++q) rows.insert(rows.end(), {existing.x[q], existing.y[q], existing.z[q], existing.radius[q]});
    take(share->exchange(rows, 4, reach), 4);
  }

  TiledSpheres out;
  // Per tile filled here: its random stream, the spheres placed and the attempts and overlap
  // tests made so far (bounded over all passes, as a packing drawn whole is).
  std::vector<std::uint64_t> stream(mine.size()), done(mine.size(), 0), tried(mine.size(), 0), looked(mine.size(), 0);
  for (std::size_t m = 0; m < mine.size(); ++m) stream[m] = tile_seed(def.seed, mine[m]);
  for (int step = 0; step < 8 * kPasses; ++step) {
    const int round = step % 8, pass = step / 8;
    const std::size_t round_first = out.centre.size();
    for (std::size_t m = 0; m < mine.size(); ++m) {
      const std::uint64_t t = mine[m];
      const std::uint64_t idx[3] = {t % n[0], (t / n[0]) % n[1], t / (n[0] * n[1])};
      if (static_cast<int>((idx[0] & 1) | ((idx[1] & 1) << 1) | ((idx[2] & 1) << 2)) != round) continue;
      const std::uint64_t first = first_place(t), quota = first_place(t + 1) - first;
      const std::uint64_t target = quota * static_cast<std::uint64_t>(pass + 1) / static_cast<std::uint64_t>(kPasses);
      Random rng(stream[m]);
      const std::uint64_t max_attempts = 1000 + 200 * quota, max_tests = 1'000'000 + 2000 * quota;
      std::uint64_t &attempts = tried[m], &tests = looked[m], &placed = done[m];
      while (placed < target) {
        if (++attempts > max_attempts || tests > max_tests) {
          Vec3 c;
          for (int a = 0; a < 3; ++a) c[a] = 0.5 * (tile_lo(idx[a], a) + tile_hi(idx[a], a));
          throw GenerateError("", "could place only " + std::to_string(placed) + " of the " + std::to_string(quota) +
                                      " particles of the part of the region around (" + std::to_string(c[0]) + ", " +
                                      std::to_string(c[1]) + ", " + std::to_string(c[2]) + ") without overlap (" +
                                      std::to_string(wanted) + " in all); enlarge the region or lower 'count'");
        }
        const double r = draw_radius(def.radius, rng);
        Vec3 x;
        bool fits = true;
        for (int a = 0; a < 3; ++a) {
          const double from = std::max(tile_lo(idx[a], a), lo[a] + r), to = std::min(tile_hi(idx[a], a), hi[a] - r);
          x[a] = rng.uniform(from, to);
          fits &= from <= to;
        }
        if (!fits || !bins->clear(x, r, tests)) continue;
        bins->add(x, r);
        out.centre.push_back(x), out.radius.push_back(r), out.place.push_back(first + placed);
        ++placed;
      }
      stream[m] = rng.state();
    }
    if (!exchanging) continue;
    // This round's spheres to the processes near them; theirs here.
    std::vector<double> rows;
    rows.reserve(5 * (out.centre.size() - round_first));
    for (std::size_t q = round_first; q < out.centre.size(); ++q)
      rows.insert(rows.end(), {out.centre[q][0], out.centre[q][1], out.centre[q][2], out.radius[q], double(out.place[q])});
    const std::vector<double> in = share->exchange(rows, 5, reach);
    take(in, 5);
    for (std::size_t q = 0; q + 5 <= in.size(); q += 5) {
      out.centre.push_back({in[q], in[q + 1], in[q + 2]});
      out.radius.push_back(in[q + 3]);
      out.place.push_back(static_cast<std::uint64_t>(in[q + 4]));
    }
  }
  return out;
}

}  // namespace cascade
