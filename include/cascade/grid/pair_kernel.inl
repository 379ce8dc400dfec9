// The grid's pair kernel and cell visit for one SIMD target: included by uniform_grid.hpp once
// per target (core/simd_foreach_target.inl), so that CASCADE_LANES names the instructions and
// every function here is compiled for them. No guard. No lambdas with intrinsics in the
// templates: GCC gives a lambda the target of where its template is instantiated, not defined.

namespace cascade {

#if CASCADE_LANES == 1
namespace CASCADE_SIMD_NS {
// AVX2 has no compress: the hits of a 4-lane step are moved to the front by a permutation of
// 32-bit lanes, one table row per hit mask (the doubles, then the ids).
struct GridCompressTable {
  alignas(32) std::int32_t pd[16][8];  // doubles: lane l is 32-bit lanes 2l, 2l + 1
  alignas(32) std::int32_t ps[16][8];  // 32-bit ids
  constexpr GridCompressTable() : pd{}, ps{} {
    for (int m = 0; m < 16; ++m) {
      int k = 0;
      for (int l = 0; l < 4; ++l)
        if (m & (1 << l)) pd[m][2 * k] = 2 * l, pd[m][2 * k + 1] = 2 * l + 1, ps[m][k] = l, ++k;
      for (int r = k; r < 4; ++r) pd[m][2 * r] = 0, pd[m][2 * r + 1] = 1, ps[m][r] = 0;
      for (int r = 4; r < 8; ++r) ps[m][r] = 0;
    }
  }
};
inline constexpr GridCompressTable kGridCompress{};
}  // namespace CASCADE_SIMD_NS
#endif

template <>
struct GridKernels<CASCADE_SIMD_TARGET> {

#if CASCADE_LANES == 2
  // d minus the nearest whole period (minimum image), as the scalar fma(-period, round(d/L), d).
  static __m512d wrap(__m512d d, double period, double inverse) {
    const __m512d n = _mm512_roundscale_pd(_mm512_mul_pd(d, _mm512_set1_pd(inverse)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    return _mm512_fnmadd_pd(_mm512_set1_pd(period), n, d);
  }
#elif CASCADE_LANES == 1
  static __m256d wrap(__m256d d, double period, double inverse) {
    const __m256d n = _mm256_round_pd(_mm256_mul_pd(d, _mm256_set1_pd(inverse)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    return _mm256_fnmadd_pd(_mm256_set1_pd(period), n, d);
  }
  // The hit lanes of v, moved to the front by the permutation pd, stored at out.
  static void put(double* out, __m256d v, __m256i pd) {
    _mm256_storeu_pd(out, _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), pd)));
  }
#endif

  /// Appends the candidates j in [b, e), j != skip, within sqrt(cutoff2) of p to `hits` from
  /// index k on, calling flush(k) (which must consume the k hits) whenever the buffer is nearly
  /// full; returns the new hit count. The arrays must be readable 8 elements past e.
  template <bool Periodic, class Flush>
  static std::uint32_t scan_candidates(const double* __restrict xs, const double* __restrict ys,
                                       const double* __restrict zs, const double p[3], std::uint32_t b,
                                       std::uint32_t e, std::uint32_t skip, double cutoff2,
                                       const detail::PeriodicImage& image, detail::HitBuffer& hits, std::uint32_t k,
                                       Flush& flush) {
    using detail::HitBuffer;
#if CASCADE_LANES == 2
    const __m512d xi = _mm512_set1_pd(p[0]), yi = _mm512_set1_pd(p[1]), zi = _mm512_set1_pd(p[2]);
    const __m512d c2 = _mm512_set1_pd(cutoff2);
    const __m256i self = _mm256_set1_epi32(static_cast<int>(skip));
    __m256i jv = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(b)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    for (std::uint32_t j0 = b; j0 < e; j0 += 8) {
      if (k > HitBuffer::kCapacity - HitBuffer::kLanes) k = flush(k);
      const std::uint32_t left = e - j0;
      __mmask8 valid = left >= 8 ? __mmask8(0xFF) : __mmask8((1u << left) - 1u);
      valid &= static_cast<__mmask8>(~_mm256_cmpeq_epi32_mask(jv, self));
      __m512d dx = _mm512_sub_pd(_mm512_loadu_pd(xs + j0), xi);
      __m512d dy = _mm512_sub_pd(_mm512_loadu_pd(ys + j0), yi);
      __m512d dz = _mm512_sub_pd(_mm512_loadu_pd(zs + j0), zi);
      if constexpr (Periodic) {
        dx = wrap(dx, image.period[0], image.inverse[0]);
        dy = wrap(dy, image.period[1], image.inverse[1]);
        dz = wrap(dz, image.period[2], image.inverse[2]);
      }
      const __m512d r2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
      const __mmask8 hit = _mm512_mask_cmp_pd_mask(valid, r2, c2, _CMP_LE_OQ);
      _mm512_storeu_pd(hits.dx + k, _mm512_maskz_compress_pd(hit, dx));
      _mm512_storeu_pd(hits.dy + k, _mm512_maskz_compress_pd(hit, dy));
      _mm512_storeu_pd(hits.dz + k, _mm512_maskz_compress_pd(hit, dz));
      _mm512_storeu_pd(hits.r2 + k, _mm512_maskz_compress_pd(hit, r2));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(hits.j + k), _mm256_maskz_compress_epi32(hit, jv));
      k += static_cast<std::uint32_t>(__builtin_popcount(hit));
      jv = _mm256_add_epi32(jv, _mm256_set1_epi32(8));
    }
#elif CASCADE_LANES == 1
    const __m256d xi = _mm256_set1_pd(p[0]), yi = _mm256_set1_pd(p[1]), zi = _mm256_set1_pd(p[2]);
    const __m256d c2 = _mm256_set1_pd(cutoff2);
    const __m128i self = _mm_set1_epi32(static_cast<int>(skip));
    const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
    __m128i jv = _mm_add_epi32(_mm_set1_epi32(static_cast<int>(b)), lane);
    for (std::uint32_t j0 = b; j0 < e; j0 += 4) {
      if (k > HitBuffer::kCapacity - HitBuffer::kLanes) k = flush(k);
      const std::uint32_t left = e - j0;
      // Valid lanes: below e and not the particle itself (a 64-bit lane mask from 32-bit tests).
      const __m128i inside = _mm_cmpgt_epi32(_mm_set1_epi32(static_cast<int>(left < 4 ? left : 4)), lane);
      const __m128i valid32 = _mm_andnot_si128(_mm_cmpeq_epi32(jv, self), inside);
      const __m256d valid = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(valid32));
      __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(xs + j0), xi);
      __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(ys + j0), yi);
      __m256d dz = _mm256_sub_pd(_mm256_loadu_pd(zs + j0), zi);
      if constexpr (Periodic) {
        dx = wrap(dx, image.period[0], image.inverse[0]);
        dy = wrap(dy, image.period[1], image.inverse[1]);
        dz = wrap(dz, image.period[2], image.inverse[2]);
      }
      const __m256d r2 = _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx)));
      const int hit = _mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(r2, c2, _CMP_LE_OQ), valid));
      const __m256i pd = _mm256_load_si256(reinterpret_cast<const __m256i*>(CASCADE_SIMD_NS::kGridCompress.pd[hit]));
      put(hits.dx + k, dx, pd);
      put(hits.dy + k, dy, pd);
      put(hits.dz + k, dz, pd);
      put(hits.r2 + k, r2, pd);
      const __m256i ps = _mm256_load_si256(reinterpret_cast<const __m256i*>(CASCADE_SIMD_NS::kGridCompress.ps[hit]));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(hits.j + k),
                       _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(_mm256_castsi128_si256(jv), ps)));
      k += static_cast<std::uint32_t>(__builtin_popcount(static_cast<unsigned>(hit)));
      jv = _mm_add_epi32(jv, _mm_set1_epi32(4));
    }
#else
    for (std::uint32_t j = b; j < e; ++j) {
      if (k == HitBuffer::kCapacity) k = flush(k);
      double dx = xs[j] - p[0];
      double dy = ys[j] - p[1];
      double dz = zs[j] - p[2];
      if constexpr (Periodic) {
        dx = std::fma(-image.period[0], std::nearbyint(dx * image.inverse[0]), dx);
        dy = std::fma(-image.period[1], std::nearbyint(dy * image.inverse[1]), dy);
        dz = std::fma(-image.period[2], std::nearbyint(dz * image.inverse[2]), dz);
      }
      const double r2 = std::fma(dz, dz, std::fma(dy, dy, dx * dx));
      hits.j[k] = j;
      hits.dx[k] = dx;
      hits.dy[k] = dy;
      hits.dz[k] = dz;
      hits.r2[k] = r2;
      k += ((r2 <= cutoff2) & (j != skip)) ? 1u : 0u;
    }
#endif
    return k;
  }

  /// Every particle of cells [cells.begin, cells.end) against its stencil (half: each pair
  /// once), the hits emitted per particle in buffer order.
  template <bool Periodic, class Emit>
  static void visit_cells(const UniformGrid& g, IndexRange cells, bool half, double cutoff2, Emit& emit) {
    const double* xs = g.pos_[0].data();
    const double* ys = g.pos_[1].data();
    const double* zs = g.pos_[2].data();
    const detail::PeriodicImage image{{g.period_[0], g.period_[1], g.period_[2]},
                                      {g.inv_period_[0], g.inv_period_[1], g.inv_period_[2]}};
    detail::HitBuffer hits;
    std::uint32_t i = 0;
    auto flush = [&](std::uint32_t count) -> std::uint32_t {
      if constexpr (std::is_invocable_v<Emit&, const NeighborBatch&>) {
        if (count > 0) emit(NeighborBatch{i, count, hits.j, hits.dx, hits.dy, hits.dz, hits.r2});
      } else {
        for (std::uint32_t k = 0; k < count; ++k)
          emit(PairGeometry{i, hits.j[k], hits.dx[k], hits.dy[k], hits.dz[k], hits.r2[k]});
      }
      return 0;
    };
    UniformGrid::SlotRange ranges[UniformGrid::kMaxRanges];
    // Cell coordinates advance with c (x fastest), so no division per cell.
    const std::size_t plane = std::size_t{g.dims_[0]} * g.dims_[1];
    UniformGrid::CellCoord at{static_cast<std::uint32_t>(cells.begin % g.dims_[0]),
                              static_cast<std::uint32_t>((cells.begin / g.dims_[0]) % g.dims_[1]),
                              static_cast<std::uint32_t>(cells.begin / plane)};
    constexpr std::uint32_t kNoSkip = ~std::uint32_t{0};
    for (std::size_t c = cells.begin; c < cells.end; ++c) {
      if (c != cells.begin && ++at.x == g.dims_[0]) {
        at.x = 0;
        if (++at.y == g.dims_[1]) at.y = 0, ++at.z;
      }
      const std::uint32_t cb = g.start_[c], ce = g.start_[c + 1];
      if (cb == ce) continue;
      const int count = g.stencil_ranges(c, at, half, ranges);
      for (i = cb; i < ce; ++i) {
        const double p[3] = {xs[i], ys[i], zs[i]};
        std::uint32_t k = 0;
        for (int r = 0; r < count; ++r) {
          // Half stencil: ranges[0] starts at the own cell, partners come after i. Full
          // stencil: the particle itself is masked out.
          const std::uint32_t b = half && r == 0 ? i + 1 : ranges[r].begin;
          k = scan_candidates<Periodic>(xs, ys, zs, p, b, ranges[r].end, half ? kNoSkip : i, cutoff2, image, hits, k,
                                        flush);
        }
        flush(k);
      }
    }
  }
};

}  // namespace cascade
