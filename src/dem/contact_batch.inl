// The batched contact law of one SIMD target: included by contact_batch_targets.hpp once per
// target (core/simd_foreach_target.inl), every function compiled for that target, in its own
// namespace with its own lanes and evaluators. No guard.

namespace cascade {
namespace CASCADE_SIMD_NS {

namespace simd {
#include "cascade/core/simd_lanes.inl"
}  // namespace simd

#include "cascade/dem/contact_model.inl"

namespace contact_batches {

// The batch's lane type: simd::Vec, and on the scalar target one lane in `double` (the contact
// law's own scalar twin, the same bits; four scalar lanes in a struct compiled to four times the
// code and took a third of this file's compile time).
#if CASCADE_LANES == 0
using BatchVec = double;
inline constexpr int kBatchLanes = 1;
inline double load(const double* p) { return *p; }
inline void store(double v, double* p) { *p = v; }
#else
using BatchVec = simd::Vec;
inline constexpr int kBatchLanes = static_cast<int>(simd::Vec::kLanes);
inline simd::Vec load(const double* p) { return simd::Vec::load(p); }
inline void store(simd::Vec v, double* p) { v.store(p); }
#endif

// base[index[l]] for the lanes of m: every lane's by plain loads where all are on (full).
template <class Mask>
[[gnu::always_inline]] inline BatchVec lanes(const double* base, const std::uint32_t* index, Mask m, bool full) {
#if CASCADE_LANES == 0
  (void)full;
  return simd::gather(base, index, m);
#else
  return full ? simd::load_lanes<BatchVec>(base, index) : simd::gather(base, index, m);
#endif
}

// The coefficients of kLanes lanes, gathered from the table by row offsets (in doubles).
template <bool kExtras, class V, class Mask>
[[gnu::always_inline]] inline contact::Coefficients<V> gather_coefficients(const PairCoefficients* table,
                                                                                  const std::uint32_t* row, Mask m) {
  const double* t = reinterpret_cast<const double*>(table);
  auto field = [&](const double PairCoefficients::*member) {
    const std::size_t offset = static_cast<std::size_t>(&(table->*member) - t);
    return simd::gather(t + offset, row, m);
  };
  // Rolling friction, cohesion and liquid bridges only where some pair has them: five gathers
  // fewer otherwise.
  return {field(&PairCoefficients::e_star), field(&PairCoefficients::g_star), field(&PairCoefficients::damping),
          field(&PairCoefficients::tangential_damping_ratio), field(&PairCoefficients::friction),
          kExtras ? field(&PairCoefficients::rolling_friction) : V(0.0),
          kExtras ? field(&PairCoefficients::cohesion) : V(0.0),
          kExtras ? field(&PairCoefficients::bridge_tension) : V(0.0),
          kExtras ? field(&PairCoefficients::bridge_volume) : V(0.0),
          kExtras ? field(&PairCoefficients::rupture) : V(0.0),
          kExtras ? field(&PairCoefficients::adhesion) : V(0.0)};
}

/// The contact law for lanes [0, b.count) of `b`, kLanes at a time in BatchVec (contact_model's
/// evaluate). kExtras: some pair
/// has rolling friction or cohesion (without, the terms are left out). kLedger: each contact's
/// dissipated energy into b.dissipated.
template <ContactLaw kLaw, bool kExtras, bool kLedger>
void contact_batch(dem_detail::ContactBatch& b, const dem_detail::ContactSources& src, const LinearStiffness& linear, double dt) {
  using Vec = BatchVec;
  constexpr int kLanes = kBatchLanes;
  static_assert(dem_detail::kContactBatch % kLanes == 0);
  const int count = b.count;
  alignas(64) std::uint32_t row[dem_detail::kContactBatch], spring[dem_detail::kContactBatch];
  alignas(64) double out_spring[3][dem_detail::kContactBatch];
  for (int l = count; l < dem_detail::kContactBatch; ++l) row[l] = spring[l] = 0;  // masked lanes: read, never used
  for (int l = 0; l < count; ++l) {
    row[l] = static_cast<std::uint32_t>(src.material[b.i[l]] * src.stride + src.material[b.j[l]]) * dem_detail::kCoefficientDoubles;
    spring[l] = 3 * b.entry[l];
  }
  for (int l0 = 0; l0 < count; l0 += kLanes) {
    const auto m = simd::first_lanes<Vec>(static_cast<std::size_t>(count - l0));
    const bool full = l0 + kLanes <= count;
    const std::uint32_t* i = b.i + l0;
    const std::uint32_t* j = b.j + l0;
    auto at = [&](const double* array, const std::uint32_t* index) { return lanes(array, index, m, full); };
    auto at3 = [&](const double* x, const double* y, const double* z, const std::uint32_t* index) {
      return contact::Lanes3<Vec>{at(x, index), at(y, index), at(z, index)};
    };
    contact::ContactPoint<Vec> p = contact::sphere_pair<Vec>(
        {load(b.d[0] + l0), load(b.d[1] + l0), load(b.d[2] + l0)}, load(b.d2 + l0),
        at3(src.vx, src.vy, src.vz, i), at3(src.wx, src.wy, src.wz, i), at(src.radius, i), at(src.inv_mass, i),
        at(src.inv_inertia, i), at3(src.vx, src.vy, src.vz, j), at3(src.wx, src.wy, src.wz, j), at(src.radius, j),
        at(src.inv_mass, j), at(src.inv_inertia, j));
    if constexpr (kLaw == ContactLaw::kLinear) p.linear_kn = load(b.linear_kn + l0);
    const std::uint32_t* k3 = spring + l0;
    const auto out = contact::evaluate<kLaw, kExtras, kLedger>(p, gather_coefficients<kExtras, Vec>(src.coefficients, row + l0, m),
                                                       linear.tangential_ratio, dt,
                                                       at3(src.springs, src.springs + 1, src.springs + 2, k3));
    store(out.spring.x, out_spring[0] + l0), store(out.spring.y, out_spring[1] + l0), store(out.spring.z, out_spring[2] + l0);
    store(out.force.x, b.force[0] + l0), store(out.force.y, b.force[1] + l0), store(out.force.z, b.force[2] + l0);
    store(out.torque_a.x, b.torque[0] + l0), store(out.torque_a.y, b.torque[1] + l0), store(out.torque_a.z, b.torque[2] + l0);
    store(out.torque_b.x, b.torque_b[0] + l0), store(out.torque_b.y, b.torque_b[1] + l0);
    store(out.torque_b.z, b.torque_b[2] + l0);
    if constexpr (kLedger) store(out.dissipated, b.dissipated + l0);
  }
  for (int l = 0; l < count; ++l)
    for (int a = 0; a < 3; ++a) src.springs[spring[l] + a] = out_spring[a][l];
}

/// The wall contacts of lanes [0, b.count), kLanes at a time: a rigid plane (infinite mass and
/// radius), the particle on side A.
template <ContactLaw kLaw, bool kExtras, bool kLedger>
void wall_batch(dem_detail::WallBatch& b, const dem_detail::ContactSources& src, double* wall_springs, const LinearStiffness& linear,
                double dt) {
  using Vec = BatchVec;
  constexpr int kLanes = kBatchLanes;
  static_assert(dem_detail::kContactBatch % kLanes == 0);
  const int count = b.count;
  alignas(64) std::uint32_t row[dem_detail::kContactBatch], spring[dem_detail::kContactBatch];
  alignas(64) double out_spring[3][dem_detail::kContactBatch];
  for (int l = count; l < dem_detail::kContactBatch; ++l) row[l] = spring[l] = 0;  // masked lanes: read, never used
  for (int l = 0; l < count; ++l) row[l] = b.coefficients[l] * dem_detail::kCoefficientDoubles, spring[l] = 3 * b.candidate[l];
  for (int l0 = 0; l0 < count; l0 += kLanes) {
    const auto m = simd::first_lanes<Vec>(static_cast<std::size_t>(count - l0));
    const bool full = l0 + kLanes <= count;
    const std::uint32_t* i = b.i + l0;
    auto at = [&](const double* array, const std::uint32_t* index) { return lanes(array, index, m, full); };
    auto at3 = [&](const double* x, const double* y, const double* z, const std::uint32_t* index) {
      return contact::Lanes3<Vec>{at(x, index), at(y, index), at(z, index)};
    };
    contact::ContactPoint<Vec> p = contact::sphere_on_fixed<Vec>(
        load(b.overlap + l0), {load(b.normal[0] + l0), load(b.normal[1] + l0), load(b.normal[2] + l0)},
        at3(src.vx, src.vy, src.vz, i), at3(src.wx, src.wy, src.wz, i), at(src.radius, i), at(src.inv_mass, i),
        at(src.inv_inertia, i));
    if constexpr (kLaw == ContactLaw::kLinear) p.linear_kn = load(b.linear_kn + l0);
    const std::uint32_t* k3 = spring + l0;
    const auto out = contact::evaluate<kLaw, kExtras, kLedger>(p, gather_coefficients<kExtras, Vec>(src.coefficients, row + l0, m),
                                                       linear.tangential_ratio, dt,
                                                       at3(wall_springs, wall_springs + 1, wall_springs + 2, k3));
    store(out.spring.x, out_spring[0] + l0), store(out.spring.y, out_spring[1] + l0), store(out.spring.z, out_spring[2] + l0);
    store(out.force.x, b.force[0] + l0), store(out.force.y, b.force[1] + l0), store(out.force.z, b.force[2] + l0);
    store(out.torque_a.x, b.torque[0] + l0), store(out.torque_a.y, b.torque[1] + l0), store(out.torque_a.z, b.torque[2] + l0);
    if constexpr (kLedger) store(out.dissipated, b.dissipated + l0);
  }
  for (int l = 0; l < count; ++l)
    for (int a = 0; a < 3; ++a) wall_springs[spring[l] + a] = out_spring[a][l];
}

}  // namespace contact_batches
}  // namespace CASCADE_SIMD_NS

template <>
struct ContactKernels<CASCADE_SIMD_TARGET> {
  template <ContactLaw kLaw, bool kExtras, bool kLedger>
  static void pairs(dem_detail::ContactBatch& b, const dem_detail::ContactSources& src, const LinearStiffness& linear,
                    double dt) {
    CASCADE_SIMD_NS::contact_batches::contact_batch<kLaw, kExtras, kLedger>(b, src, linear, dt);
  }
  template <ContactLaw kLaw, bool kExtras, bool kLedger>
  static void walls(dem_detail::WallBatch& b, const dem_detail::ContactSources& src, double* wall_springs,
                    const LinearStiffness& linear, double dt) {
    CASCADE_SIMD_NS::contact_batches::wall_batch<kLaw, kExtras, kLedger>(b, src, wall_springs, linear, dt);
  }
};

}  // namespace cascade
