// The DEM integrator's loop (the second half kick of the last step, the first half kick and
// drift of this one) for one SIMD target: included by dem_integrate.cpp once per target, so
// that `#pragma omp simd` vectorises it for that target's registers. No guard.

namespace cascade {

template <>
struct KickKernels<CASCADE_SIMD_TARGET> {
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
  #pragma omp simd reduction(max : max_move2) reduction(min : blown, outside)
    for (std::size_t i = b; i < e; ++i) {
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
