// The DEM integrator's loop (the second half kick of the last step, the first half kick and
// drift of this one) for one SIMD target: included by dem_integrate.cpp once per target, so
// that it runs in that target's lanes (simd::Vec; the scalar target's loop is plain C++). No guard.

namespace cascade {
namespace CASCADE_SIMD_NS {
namespace simd {
#include "cascade/core/simd_lanes.inl"
}  // namespace simd
}  // namespace CASCADE_SIMD_NS

template <>
struct KickKernels<CASCADE_SIMD_TARGET> {
#if CASCADE_LANES >= 1
  // kick's loop in this target's lanes (GCC leaves the loop below scalar on AVX2 — its
  // reductions' accesses "not affine" without masked instructions — and with the periodic wrap
  // on AVX-512 too), Vec::kLanes slots at a time from b while that many remain; returns where it
  // stopped. Each expression is the scalar loop's, in its order, so the bits are the same.
  template <bool kSecondHalf, bool kFirstHalf, bool kWrap>
  static std::size_t kick_lanes(const dem_detail::KickArrays& a, std::size_t b, std::size_t e, const double* gh,
                                const double* lo, const double* hi, double limit2, double& max_move2, std::size_t& blown,
                                std::size_t& outside) {
    using V = CASCADE_SIMD_NS::simd::Vec;
    using M = CASCADE_SIMD_NS::simd::Mask;
    constexpr std::size_t kLanes = V::kLanes;
    const V half = 0.5 * a.dt, dt = a.dt, lim = limit2, largest = std::numeric_limits<double>::max();
    const V g0 = gh[0], g1 = gh[1], g2 = gh[2];
    V moved = max_move2;
    const auto ld = [](const double* p) { return V::loadu(p); };
    const auto first_set = [](M m) { return static_cast<std::size_t>(__builtin_ctz(CASCADE_SIMD_NS::simd::bits(m))); };
    std::size_t i = b;
    for (; i + kLanes <= e; i += kLanes) {
      const V im = ld(a.inv_mass + i) * half, ii = ld(a.inv_inertia + i) * half;
      V ux = ld(a.vx + i), uy = ld(a.vy + i), uz = ld(a.vz + i);
      V sx = ld(a.wx + i), sy = ld(a.wy + i), sz = ld(a.wz + i);
      const V fx = ld(a.fx + i), fy = ld(a.fy + i), fz = ld(a.fz + i);
      const V tx = ld(a.tx + i), ty = ld(a.ty + i), tz = ld(a.tz + i);
      M stop = V(0.0) != V(0.0);
      if constexpr (kSecondHalf) {
        ux = ux + (fx * im + g0), uy = uy + (fy * im + g1), uz = uz + (fz * im + g2);
        sx = sx + tx * ii, sy = sy + ty * ii, sz = sz + tz * ii;
        const V v2 = ux * ux + uy * uy + uz * uz, w2 = sx * sx + sy * sy + sz * sz;
        stop = !(v2 <= lim) | !(w2 <= largest);
        if (any(stop)) blown = std::min(blown, i + first_set(stop));
      }
      if constexpr (kFirstHalf) {
        const V kx = ux + fx * im + g0, ky = uy + fy * im + g1, kz = uz + fz * im + g2;
        const V qx = sx + tx * ii, qy = sy + ty * ii, qz = sz + tz * ii;
        ux = select(stop, ux, kx), uy = select(stop, uy, ky), uz = select(stop, uz, kz);
        sx = select(stop, sx, qx), sy = select(stop, sy, qy), sz = select(stop, sz, qz);
        const V x = ld(a.x + i), y = ld(a.y + i), z = ld(a.z + i);
        V cx = x + kx * dt, cy = y + ky * dt, cz = z + kz * dt;
        // The periodic wrap of an axis, and the move since the last rebuild (minimum image).
        const auto drift = [&](int axis, V& c, const float* c0) {
          const V from = V::loadu_floats(c0 + i);
          V d = c - from;
          if constexpr (kWrap) {
            if (a.wrap[axis]) {
              const V length = a.period[axis], inv = a.inv_period[axis], start = a.domain->min[axis];
              const V wrapped = c - length * vfloor((c - start) * inv);
              const V dw = wrapped - from;
              c = wrapped, d = dw - length * vround(dw * inv);
            }
          }
          return d;
        };
        const V dx = drift(0, cx, a.x0), dy = drift(1, cy, a.y0), dz = drift(2, cz, a.z0);
        // The range test also catches NaN.
        const auto outside_of = [](V c, double l, double h) { return !(c >= V(l)) | !(c <= V(h)); };
        const M out = (outside_of(cx, lo[0], hi[0]) | outside_of(cy, lo[1], hi[1]) | outside_of(cz, lo[2], hi[2])) & !stop;
        if (any(out)) outside = std::min(outside, i + first_set(out));
        moved = vmax(dx * dx + dy * dy + dz * dz, moved);  // a NaN move keeps the old
        select(stop, x, cx).storeu(a.x + i), select(stop, y, cy).storeu(a.y + i), select(stop, z, cz).storeu(a.z + i);
        const V zero = 0.0;
        for (double* f : {a.fx, a.fy, a.fz, a.tx, a.ty, a.tz}) zero.storeu(f + i);
      }
      ux.storeu(a.vx + i), uy.storeu(a.vy + i), uz.storeu(a.vz + i);
      sx.storeu(a.wx + i), sy.storeu(a.wy + i), sz.storeu(a.wz + i);
    }
    alignas(64) double m[kLanes];
    moved.store(m);
    for (double v : m) max_move2 = std::max(max_move2, v);
    return i;
  }
#endif
  template <bool kSecondHalf, bool kFirstHalf, bool kWrap>
  static void kick(const dem_detail::KickArrays& a, std::size_t b, std::size_t e, double& max_move2, std::size_t& blown,
                   std::size_t& outside) {
    // No branch in the loop, so that it vectorises: it streams the whole state once per step.
    const std::size_t n = a.n;
    const dem::ParticleState state{a.x,  a.y,  a.z,  a.vx, a.vy, a.vz,    a.wx,       a.wy,          a.wz,    a.fx, a.fy,
                                   a.fz, a.tx, a.ty, a.tz, nullptr, a.inv_mass, a.inv_inertia, nullptr, a.x0, a.y0, a.z0};
    const Box& box = *a.domain;
    const dem::KickConstants k = dem::kick_constants(a.dt, box.min.data(), box.max.data(), a.wrap, a.period,
                                                     a.inv_period, a.gravity, a.max_speed);
    // The second half kick of the previous step (and the first slot that blew up: NaN, or
    // faster than max_speed; it keeps that velocity, which the error reports), then the first
    // half kick and drift of this step (the largest squared move since the last rebuild, the
    // first slot that left the domain or is not finite): in one pass they cost one read of the
    // state, with the same arithmetic as apart.
    std::size_t from = b;
#if CASCADE_LANES >= 1
    // In explicit lanes (measured: the loop alone was 80 % of a 10^7-sphere step on AVX2); the
    // tail runs the loop below.
    from = kick_lanes<kSecondHalf, kFirstHalf, kWrap>(a, b, e, k.gh, k.lo, k.hi, k.limit2, max_move2, blown, outside);
#endif
  #pragma omp simd reduction(max : max_move2) reduction(min : blown, outside)
    for (std::size_t i = from; i < e; ++i) {
      const dem::KickOutcome o = dem::kick_particle<kSecondHalf, kFirstHalf, kWrap>(i, state, k);
      if constexpr (kSecondHalf) blown = std::min(blown, o.stop ? i : n);
      if constexpr (kFirstHalf) {
        outside = std::min(outside, o.outside ? i : n);
        max_move2 = std::max(max_move2, o.move2);
      }
    }
  }
};

}  // namespace cascade
