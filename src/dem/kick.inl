// The DEM integrator's loop (the second half kick of the last step, the first half kick and
// drift of this one) for one SIMD target: included by dem_integrate.cpp once per target, so
// that `#pragma omp simd` vectorises it for that target's registers (on AVX2, where GCC leaves
// that loop scalar, the kick is written in explicit lanes). No guard.

namespace cascade {

template <>
struct KickKernels<CASCADE_SIMD_TARGET> {
#if CASCADE_LANES == 1
  // kick's loop, four slots at a time from b while four remain; returns where it stopped. Each
  // expression is the scalar loop's, in its order (floor and nearbyint as _mm256_round_pd's).
  template <bool kSecondHalf, bool kFirstHalf, bool kWrap>
  static std::size_t kick_avx2(const dem_detail::KickArrays& a, std::size_t b, std::size_t e, const double* gh,
                               const double* lo, const double* hi, double limit2, double& max_move2, std::size_t& blown,
                               std::size_t& outside) {
    const __m256d half = _mm256_set1_pd(0.5 * a.dt), dt = _mm256_set1_pd(a.dt), lim = _mm256_set1_pd(limit2);
    const __m256d largest = _mm256_set1_pd(std::numeric_limits<double>::max());
    const __m256d g0 = _mm256_set1_pd(gh[0]), g1 = _mm256_set1_pd(gh[1]), g2 = _mm256_set1_pd(gh[2]);
    __m256d moved = _mm256_set1_pd(max_move2);
    const auto ld = [](const double* p) { return _mm256_loadu_pd(p); };
    const auto add = [](__m256d x, __m256d y) { return _mm256_add_pd(x, y); };
    const auto mul = [](__m256d x, __m256d y) { return _mm256_mul_pd(x, y); };
    const auto pick = [](__m256d m, __m256d if_set, __m256d if_not) { return _mm256_blendv_pd(if_not, if_set, m); };
    std::size_t i = b;
    for (; i + 4 <= e; i += 4) {
      const __m256d im = mul(ld(a.inv_mass + i), half), ii = mul(ld(a.inv_inertia + i), half);
      __m256d ux = ld(a.vx + i), uy = ld(a.vy + i), uz = ld(a.vz + i);
      __m256d sx = ld(a.wx + i), sy = ld(a.wy + i), sz = ld(a.wz + i);
      const __m256d fx = ld(a.fx + i), fy = ld(a.fy + i), fz = ld(a.fz + i);
      const __m256d tx = ld(a.tx + i), ty = ld(a.ty + i), tz = ld(a.tz + i);
      __m256d stop = _mm256_setzero_pd();
      if constexpr (kSecondHalf) {
        ux = add(ux, add(mul(fx, im), g0)), uy = add(uy, add(mul(fy, im), g1)), uz = add(uz, add(mul(fz, im), g2));
        sx = add(sx, mul(tx, ii)), sy = add(sy, mul(ty, ii)), sz = add(sz, mul(tz, ii));
        const __m256d v2 = add(add(mul(ux, ux), mul(uy, uy)), mul(uz, uz));
        const __m256d w2 = add(add(mul(sx, sx), mul(sy, sy)), mul(sz, sz));
        stop = _mm256_or_pd(_mm256_cmp_pd(v2, lim, _CMP_NLE_UQ), _mm256_cmp_pd(w2, largest, _CMP_NLE_UQ));
        const int bits = _mm256_movemask_pd(stop);
        if (bits) blown = std::min(blown, i + static_cast<std::size_t>(__builtin_ctz(static_cast<unsigned>(bits))));
      }
      if constexpr (kFirstHalf) {
        const __m256d kx = add(add(ux, mul(fx, im)), g0), ky = add(add(uy, mul(fy, im)), g1), kz = add(add(uz, mul(fz, im)), g2);
        const __m256d qx = add(sx, mul(tx, ii)), qy = add(sy, mul(ty, ii)), qz = add(sz, mul(tz, ii));
        ux = pick(stop, ux, kx), uy = pick(stop, uy, ky), uz = pick(stop, uz, kz);
        sx = pick(stop, sx, qx), sy = pick(stop, sy, qy), sz = pick(stop, sz, qz);
        const __m256d x = ld(a.x + i), y = ld(a.y + i), z = ld(a.z + i);
        __m256d cx = add(x, mul(kx, dt)), cy = add(y, mul(ky, dt)), cz = add(z, mul(kz, dt));
        // The periodic wrap of an axis, and the move since the last rebuild (minimum image).
        const auto drift = [&](int axis, __m256d& c, const float* c0) {
          const __m256d from = _mm256_cvtps_pd(_mm_loadu_ps(c0 + i));
          __m256d d = _mm256_sub_pd(c, from);
          if constexpr (kWrap) {
            if (a.wrap[axis]) {
              const __m256d length = _mm256_set1_pd(a.period[axis]), inv = _mm256_set1_pd(a.inv_period[axis]);
              const __m256d start = _mm256_set1_pd(a.domain->min[axis]);
              const __m256d wrapped = _mm256_sub_pd(c, mul(length, _mm256_floor_pd(mul(_mm256_sub_pd(c, start), inv))));
              const __m256d dw = _mm256_sub_pd(wrapped, from);
              const __m256d images = _mm256_round_pd(mul(dw, inv), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
              c = wrapped, d = _mm256_sub_pd(dw, mul(length, images));
            }
          }
          return d;
        };
        const __m256d dx = drift(0, cx, a.x0), dy = drift(1, cy, a.y0), dz = drift(2, cz, a.z0);
        const auto outside_of = [](__m256d c, double l, double h) {
          return _mm256_or_pd(_mm256_cmp_pd(c, _mm256_set1_pd(l), _CMP_NGE_UQ), _mm256_cmp_pd(c, _mm256_set1_pd(h), _CMP_NLE_UQ));
        };
        const __m256d out = _mm256_andnot_pd(stop, _mm256_or_pd(_mm256_or_pd(outside_of(cx, lo[0], hi[0]), outside_of(cy, lo[1], hi[1])),
                                                                  outside_of(cz, lo[2], hi[2])));
        const int bits = _mm256_movemask_pd(out);
        if (bits) outside = std::min(outside, i + static_cast<std::size_t>(__builtin_ctz(static_cast<unsigned>(bits))));
        moved = _mm256_max_pd(add(add(mul(dx, dx), mul(dy, dy)), mul(dz, dz)), moved);  // a NaN move keeps the old
        _mm256_storeu_pd(a.x + i, pick(stop, x, cx)), _mm256_storeu_pd(a.y + i, pick(stop, y, cy));
        _mm256_storeu_pd(a.z + i, pick(stop, z, cz));
        const __m256d zero = _mm256_setzero_pd();
        for (double* f : {a.fx, a.fy, a.fz, a.tx, a.ty, a.tz}) _mm256_storeu_pd(f + i, zero);
      }
      _mm256_storeu_pd(a.vx + i, ux), _mm256_storeu_pd(a.vy + i, uy), _mm256_storeu_pd(a.vz + i, uz);
      _mm256_storeu_pd(a.wx + i, sx), _mm256_storeu_pd(a.wy + i, sy), _mm256_storeu_pd(a.wz + i, sz);
    }
    alignas(32) double m[4];
    _mm256_store_pd(m, moved);
    for (double v : m) max_move2 = std::max(max_move2, v);
    return i;
  }
#endif
  template <bool kSecondHalf, bool kFirstHalf, bool kWrap>
  static void kick(const dem_detail::KickArrays& a, std::size_t b, std::size_t e, double& max_move2, std::size_t& blown,
                   std::size_t& outside) {
    // One restrict pointer per array and no branch in the loop, so that it vectorises: it
    // streams the whole state once per step.
    const std::size_t n = a.n;
    const double dt = a.dt, half = 0.5 * dt;
    double* __restrict x = a.x;
    double* __restrict y = a.y;
    double* __restrict z = a.z;
    double* __restrict vx = a.vx;
    double* __restrict vy = a.vy;
    double* __restrict vz = a.vz;
    double* __restrict wx = a.wx;
    double* __restrict wy = a.wy;
    double* __restrict wz = a.wz;
    double* __restrict fx = a.fx;
    double* __restrict fy = a.fy;
    double* __restrict fz = a.fz;
    double* __restrict tx = a.tx;
    double* __restrict ty = a.ty;
    double* __restrict tz = a.tz;
    const double* __restrict inv_mass = a.inv_mass;
    const double* __restrict inv_inertia = a.inv_inertia;
    const float* __restrict x0 = a.x0;
    const float* __restrict y0 = a.y0;
    const float* __restrict z0 = a.z0;
    const Box& box = *a.domain;
    const bool* wrap = a.wrap;
    double lo[3], hi[3], length[3], inv_length[3], start[3];
    for (int c = 0; c < 3; ++c) {
      // Periodic axes never fail the range test; their coordinates wrap instead.
      lo[c] = wrap[c] ? -std::numeric_limits<double>::max() : box.min[c];
      hi[c] = wrap[c] ? std::numeric_limits<double>::max() : box.max[c];
      length[c] = a.period[c], inv_length[c] = a.inv_period[c], start[c] = box.min[c];
    }
    const double gh[3] = {a.gravity[0] * half, a.gravity[1] * half, a.gravity[2] * half};
    const double limit2 = a.max_speed * a.max_speed;
    constexpr double kLargest = std::numeric_limits<double>::max();
    // The periodic wrap of one axis, and the move since the last rebuild (minimum image).
    auto drift = [&](int axis, double& c, double c0) {
      double d = c - c0;
      if constexpr (kWrap) {
        const double wrapped = c - length[axis] * std::floor((c - start[axis]) * inv_length[axis]);
        double dw = wrapped - c0;
        dw -= length[axis] * std::nearbyint(dw * inv_length[axis]);
        c = wrap[axis] ? wrapped : c;
        d = wrap[axis] ? dw : d;
      }
      return d;
    };
    // The second half kick of the previous step (and the first slot that blew up: NaN, or
    // faster than max_speed; it keeps that velocity, which the error reports), then the first
    // half kick and drift of this step (the largest squared move since the last rebuild, the
    // first slot that left the domain or is not finite): in one pass they cost one read of the
    // state, with the same arithmetic as apart.
    std::size_t from = b;
#if CASCADE_LANES == 1
    // AVX2 in explicit lanes: GCC leaves the loop below scalar on this target (its reductions'
    // accesses "not affine" without masked instructions; measured: 80 % of a 10^7-sphere step).
    // The same operations in the same order, so the same bits; the tail runs the loop below.
    from = kick_avx2<kSecondHalf, kFirstHalf, kWrap>(a, b, e, gh, lo, hi, limit2, max_move2, blown, outside);
#endif
  #pragma omp simd reduction(max : max_move2) reduction(min : blown, outside)
    for (std::size_t i = from; i < e; ++i) {
      const double im = inv_mass[i] * half, ii = inv_inertia[i] * half;
      double ux = vx[i], uy = vy[i], uz = vz[i], sx = wx[i], sy = wy[i], sz = wz[i];
      bool stop = false;
      if constexpr (kSecondHalf) {
        ux += fx[i] * im + gh[0], uy += fy[i] * im + gh[1], uz += fz[i] * im + gh[2];
        sx += tx[i] * ii, sy += ty[i] * ii, sz += tz[i] * ii;
        const double v2 = ux * ux + uy * uy + uz * uz, w2 = sx * sx + sy * sy + sz * sz;
        stop = !(v2 <= limit2) || !(w2 <= kLargest);
        blown = std::min(blown, stop ? i : n);
      }
      if constexpr (kFirstHalf) {
        const double kx = ux + fx[i] * im + gh[0], ky = uy + fy[i] * im + gh[1], kz = uz + fz[i] * im + gh[2];
        const double qx = sx + tx[i] * ii, qy = sy + ty[i] * ii, qz = sz + tz[i] * ii;
        ux = stop ? ux : kx, uy = stop ? uy : ky, uz = stop ? uz : kz;
        sx = stop ? sx : qx, sy = stop ? sy : qy, sz = stop ? sz : qz;
        double cx = x[i] + kx * dt, cy = y[i] + ky * dt, cz = z[i] + kz * dt;
        const double dx = drift(0, cx, double(x0[i])), dy = drift(1, cy, double(y0[i])), dz = drift(2, cz, double(z0[i]));
        // The range test also catches NaN.
        const bool out = !(cx >= lo[0] && cx <= hi[0]) || !(cy >= lo[1] && cy <= hi[1]) || !(cz >= lo[2] && cz <= hi[2]);
        outside = std::min(outside, out && !stop ? i : n);
        max_move2 = std::max(max_move2, dx * dx + dy * dy + dz * dz);
        x[i] = stop ? x[i] : cx, y[i] = stop ? y[i] : cy, z[i] = stop ? z[i] : cz;
      }
      vx[i] = ux, vy[i] = uy, vz[i] = uz, wx[i] = sx, wy[i] = sy, wz[i] = sz;
      if constexpr (kFirstHalf) fx[i] = fy[i] = fz[i] = tx[i] = ty[i] = tz[i] = 0.0;
    }
  }
};

}  // namespace cascade
