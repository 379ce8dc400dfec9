#pragma once
/// \file Triangle-to-triangle distance: the shortest distance of two triangles and the two
/// closest points, by four methods (exact, penalty, hybrid per pair, hybrid per batch), each
/// scalar or SIMD over packed structure-of-arrays batches. docs/narrowphase.md has the
/// derivations, the accuracy of each method and the flop model.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/narrowphase/triangle_kernels.hpp"

namespace cascade::narrowphase {

using kernel::PenaltyParameters;

/// A triangle by its vertices: v[k] = (x, y, z) of vertex k.
struct Triangle {
  double v[3][3];
};

/// The closest points p (on the first triangle) and q (on the second) and their distance.
struct TriangleDistance {
  double distance = 0;
  double p[3] = {0, 0, 0};
  double q[3] = {0, 0, 0};
  bool touching = false;   ///< the triangles intersect or touch (distance 0 / below tolerance)
  bool converged = true;   ///< penalty: the certificate holds (always true for exact)
};

/// Exact distance (9 edge–edge, 6 vertex–face, 6 edge–face crossings).
[[nodiscard]] TriangleDistance exact_distance(const Triangle& a, const Triangle& b);
/// The penalty method alone; `converged` says whether its answer is certified.
[[nodiscard]] TriangleDistance penalty_distance(const Triangle& a, const Triangle& b,
                                                const PenaltyParameters& parameters = {});

/// Distance from point p to triangle t (the scalar twin of point_to_many).
[[nodiscard]] double point_triangle_distance(const double p[3], const Triangle& t);

enum class Method : std::uint8_t { kExact, kPenalty, kHybridPair, kHybridBatch };
[[nodiscard]] std::string_view to_string(Method m);
[[nodiscard]] std::optional<Method> parse_method(std::string_view name);  ///< "exact", "penalty", "hybrid-pair", "hybrid-batch"

/// Pairs per batch of the hybrid-batch method and the padding of every packed array.
inline constexpr std::size_t kBatch = 8;

/// A read-only run of packed triangles: nine coordinate arrays (64-byte aligned, readable up
/// to the next multiple of kBatch) and the count.
struct TriangleView {
  const double* c[9];
  std::size_t size;
};

/// Triangles as nine 64-byte aligned coordinate arrays (x, y, z of vertex 0, 1, 2), padded
/// with degenerate triangles at the origin to a multiple of kBatch.
class TriangleSoA {
 public:
  TriangleSoA() = default;
  explicit TriangleSoA(std::size_t n) { resize(n); }
  void resize(std::size_t n);
  /// Grows to at least n triangles keeping the current ones (never shrinks, no refill).
  void reserve_grow(std::size_t n);
  [[nodiscard]] std::size_t size() const { return n_; }
  void set(std::size_t i, const Triangle& t);
  [[nodiscard]] Triangle get(std::size_t i) const;
  /// Coordinate k = 3·vertex + axis.
  [[nodiscard]] const double* coordinate(int k) const { return c_[k].data(); }
  [[nodiscard]] double* coordinate(int k) { return c_[k].data(); }
  [[nodiscard]] TriangleView view() const { return view(0, n_); }
  /// Triangles [begin, begin + count); begin must be a multiple of kBatch.
  [[nodiscard]] TriangleView view(std::size_t begin, std::size_t count) const;

 private:
  AlignedVector<double> c_[9];
  std::size_t n_ = 0;
};

/// Distances from point p to every triangle of `t` into `out` (resized when too small), in
/// SIMD: the mesh pre-check's sweep.
void point_to_many(const double p[3], const TriangleView& t, AlignedVector<double>& out);

/// Per-pair answers, structure of arrays, padded like TriangleSoA.
struct DistanceSoA {
  enum Flag : std::uint8_t { kTouching = 1, kConverged = 2, kRecomputed = 4 };
  AlignedVector<double> distance, px, py, pz, qx, qy, qz;
  AlignedVector<std::uint8_t> flags;
  void resize(std::size_t n);
  [[nodiscard]] TriangleDistance get(std::size_t i) const;
};

/// What a batch run did: pairs the exact method recomputed after penalty failed.
struct BatchStats {
  std::size_t pairs = 0;
  std::size_t penalty_failures = 0;  ///< pairs whose penalty answer was not certified
  std::size_t recomputed = 0;        ///< pairs the exact method recomputed (hybrids)
};

/// Options of a batch run.
struct BatchOptions {
  Method method = Method::kHybridPair;
  bool simd = true;
  PenaltyParameters penalty{};
  /// hybrid-batch: a batch whose failed pairs exceed this many is recomputed whole (SIMD
  /// exact); fewer failures are recomputed pair by pair. 0: any failure reruns the batch.
  unsigned batch_threshold = 0;
};

/// Distances of the pairs (a[i], b[i]), i < a.size() (== b.size()), into `out` (resized only
/// when it is too small: no allocation in steady use).
BatchStats pair_distances(const TriangleSoA& a, const TriangleSoA& b, DistanceSoA& out,
                          const BatchOptions& options);
BatchStats pair_distances(const TriangleView& a, const TriangleView& b, DistanceSoA& out,
                          const BatchOptions& options);

/// The seed's layout: one triangle of particle A against every triangle of B.
BatchStats one_to_many(const Triangle& a, const TriangleSoA& b, DistanceSoA& out,
                       const BatchOptions& options);
BatchStats one_to_many(const Triangle& a, const TriangleView& b, DistanceSoA& out,
                       const BatchOptions& options);

}  // namespace cascade::narrowphase
