#pragma once
/// \file The scene builder's generators, callable without a scene file: a lattice filling a
/// box, random sequential addition without overlap, the walls of a box. The scene reader's
/// [[generate]] tables call them (docs/scene-format.md); benchmarks and tests build scenes with
/// them directly. Each draws its radii (and positions) from the Random it is given, in a fixed
/// order: the same seed gives the same spheres.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/math.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

/// Radii of generated spheres: one value (min == max), uniform in [min, max], or log-normal
/// with median sqrt(min max) and [min, max] at ±2σ, truncated.
struct RadiusDef {
  double min = 0, max = 0;
  bool lognormal = false;
  /// A sieve curve by mass instead: (diameter [m], cumulative mass fraction) in ascending
  /// order, the last fraction 1; between points the mass is spread evenly over the diameter.
  /// min and max are then half its first and last diameters (psd_radius_range).
  std::vector<std::array<double, 2>> psd;
};

/// Checks a sieve curve (at least two points, diameters > 0 and increasing, fractions in
/// [0, 1], not decreasing, the last 1); GenerateError("psd", ...) otherwise.
void validate_psd(const std::vector<std::array<double, 2>>& psd);

/// One radius drawn from the definition (by number, so that a sieve curve holds by mass).
[[nodiscard]] double draw_radius(const RadiusDef& radius, Random& rng);

/// A cylinder: the disc of `radius` around `base`, swept `length` along the unit `axis`.
struct Cylinder {
  Vec3 base{};
  Vec3 axis{0, 0, 1};
  double radius = 0, length = 0;
  [[nodiscard]] bool contains(const Vec3& x) const;
  [[nodiscard]] Box bounds() const;
};

/// A face of a triangle mesh (an inlet) swept `length` along the unit `direction`: the layer
/// in front of it that particles entering through it are placed in.
struct SweptFace {
  std::vector<std::array<Vec3, 3>> triangles;
  Vec3 direction{0, 0, -1};
  double length = 0;
  [[nodiscard]] Box bounds() const;
  [[nodiscard]] double area() const;
};

/// A simple cubic lattice in `region`: centres max radius from its faces, `spacing` apart
/// (at least the largest diameter).
struct LatticeDef {
  Box region;
  double spacing = 0;
  RadiusDef radius;
};

/// `count` spheres placed at random in `region`, each where it overlaps neither the spheres
/// placed before it nor `existing` ones; gives up after 1000 + 200·count attempts.
struct RandomPackingDef {
  Box region;
  std::uint64_t count = 0;
  RadiusDef radius;
  /// Inside this cylinder instead of the box (`region` is then ignored).
  std::optional<Cylinder> cylinder;
  /// Place as many as fit in the attempts instead of refusing (insertion during a run).
  bool best_effort = false;
  /// Or in front of this face: a point of it (uniform by area), then r to length − r along
  /// its direction.
  std::optional<SweptFace> face;
};

/// What a generator places, in placement order.
struct GeneratedSpheres {
  std::vector<Vec3> centre;
  std::vector<double> radius;
};

/// The spheres already in a scene (positions and radii), for the random packing's overlap test.
struct ExistingSpheres {
  std::span<const double> x, y, z, radius;
};

/// A generator's refusal: the message, and the setting it is about ("spacing", "count"; empty:
/// the generator as a whole), so that the scene reader can point at its line.
class GenerateError : public Error {
 public:
  GenerateError(std::string key, const std::string& message) : Error(message), key_(std::move(key)) {}
  [[nodiscard]] const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// At most this many spheres from one generator (10^8).
inline constexpr std::uint64_t kMaxGenerated = 100'000'000;

[[nodiscard]] GeneratedSpheres generate_lattice(const LatticeDef& def, Random& rng);
/// The same spheres, in the same order, handed to `f(centre, radius)` one by one without being
/// stored: a process that builds only its share of a large lattice holds none of the rest.
void for_each_lattice_sphere(const LatticeDef& def, Random& rng, const std::function<void(Vec3, double)>& f);

/// The six inner faces of a box as plane walls (the scene's `type = "box"`), labelled
/// "LABEL x-min", "LABEL x-max", ... .
[[nodiscard]] std::vector<Wall> box_walls(const Box& box, int material, const std::string& label);
[[nodiscard]] GeneratedSpheres generate_random_packing(const RandomPackingDef& def, Random& rng,
                                                       const ExistingSpheres& existing);

/// A random packing that a process can build near its own box only (docs/scene-format.md
/// "Random packings", the scene's [[generate]] kind = "random"): the region is cut into equal
/// tiles of about 256 spheres, at least one largest diameter wide (this packing's and the
/// spheres already there: `radius_bound`, the same on every process); of the N spheres tile t
/// takes floor((W_t N + U) / W) − floor((W_{t−1} N + U) / W) — W_t the room its centres have in
/// the tiles up to t, U a random offset in [0, W) — so the counts add up to N exactly and follow
/// the room; each tile is filled by random sequential addition from its own random stream, in
/// four passes of eight rounds by the parity of the tiles' indices, so that tiles filled at the
/// same time never touch and a tile's spheres avoid those its neighbours placed before and
/// `existing`. A sphere's place in the packing is its tile's first place plus its place in the
/// tile. Solid fractions to about 0.3 (a packing drawn whole reached about 0.32).
struct TiledPackingDef {
  Box region;
  std::uint64_t count = 0;
  RadiusDef radius;
  std::uint64_t seed = 0;
  double radius_bound = 0;  ///< no existing sphere is larger (0: this packing's largest)
};
/// How a process takes part: it fills the tiles whose centres `fills`, and after each round
/// `exchange` (Halo::share_near's contract: rows of doubles, a position first, to every process
/// within a width of it; collective) brings the others' spheres near its box. `existing` is
/// then this process's spheres only (the others' near ones come by `exchange` too). Without a
/// share every tile is filled here.
struct TileShare {
  std::function<bool(Vec3)> fills;
  std::function<std::vector<double>(std::span<const double>, std::size_t, double)> exchange;
};
/// The spheres of the tiles filled here and those the others sent, each with its place.
struct TiledSpheres {
  std::vector<Vec3> centre;
  std::vector<double> radius;
  std::vector<std::uint64_t> place;
};
[[nodiscard]] TiledSpheres generate_tiled_packing(const TiledPackingDef& def, const ExistingSpheres& existing,
                                                  const TileShare* share = nullptr);

}  // namespace cascade
