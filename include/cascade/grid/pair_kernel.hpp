#pragma once
/// \file The innermost loop of every grid traversal: one particle against a contiguous run of
/// sorted candidates. Candidates within the cutoff are appended to a hit buffer without
/// branching (about one candidate in six is a hit, so a branch per candidate would mispredict
/// constantly); the caller's callback then runs over the buffer. The AVX-512 and the scalar
/// kernel perform the same operations in the same order, so they find the same pairs with the
/// same rounding; pairs leave in the order of a plain double loop.

#include <cmath>
#include <cstdint>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#define CASCADE_PAIR_KERNEL_AVX512 1
// GCC 12 reports a false "may be used uninitialized" inside its own AVX-512 headers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#else
#define CASCADE_PAIR_KERNEL_AVX512 0
#endif

namespace cascade::detail {

/// Hits of one particle: partner slot, separation and squared distance (structure of arrays).
struct HitBuffer {
  static constexpr std::uint32_t kCapacity = 256;  ///< flushed when fewer than kLanes remain
  static constexpr std::uint32_t kLanes = 8;       ///< a vector step writes 8 entries
  alignas(64) std::uint32_t j[kCapacity + kLanes];
  alignas(64) double dx[kCapacity + kLanes];
  alignas(64) double dy[kCapacity + kLanes];
  alignas(64) double dz[kCapacity + kLanes];
  alignas(64) double r2[kCapacity + kLanes];
};

/// Minimum image on periodic axes: period and its inverse, 0 on open axes.
struct PeriodicImage {
  double period[3];
  double inverse[3];
};

/// Appends the candidates j in [b, e), j != skip, within sqrt(cutoff2) of p to `hits` from
/// index k on, calling flush(k) (which must consume the k hits) whenever the buffer is nearly
/// full; returns the new hit count. The arrays must be readable 8 elements past e.
template <bool Periodic, class Flush>
inline std::uint32_t scan_candidates(const double* __restrict xs, const double* __restrict ys,
                                     const double* __restrict zs, const double p[3],
                                     std::uint32_t b, std::uint32_t e, std::uint32_t skip,
                                     double cutoff2, const PeriodicImage& image, HitBuffer& hits,
                                     std::uint32_t k, Flush& flush) {
#if CASCADE_PAIR_KERNEL_AVX512
  const __m512d xi = _mm512_set1_pd(p[0]), yi = _mm512_set1_pd(p[1]), zi = _mm512_set1_pd(p[2]);
  const __m512d c2 = _mm512_set1_pd(cutoff2);
  const __m256i self = _mm256_set1_epi32(static_cast<int>(skip));
  __m256i jv = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(b)),
                                _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  for (std::uint32_t j0 = b; j0 < e; j0 += 8) {
    if (k > HitBuffer::kCapacity - HitBuffer::kLanes) k = flush(k);
    const std::uint32_t left = e - j0;
    __mmask8 valid = left >= 8 ? __mmask8(0xFF) : __mmask8((1u << left) - 1u);
    valid &= static_cast<__mmask8>(~_mm256_cmpeq_epi32_mask(jv, self));
    __m512d dx = _mm512_sub_pd(_mm512_loadu_pd(xs + j0), xi);
    __m512d dy = _mm512_sub_pd(_mm512_loadu_pd(ys + j0), yi);
    __m512d dz = _mm512_sub_pd(_mm512_loadu_pd(zs + j0), zi);
    if constexpr (Periodic) {
      constexpr int kNearest = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
      auto wrap = [](__m512d d, double period, double inverse) {
        const __m512d n = _mm512_roundscale_pd(_mm512_mul_pd(d, _mm512_set1_pd(inverse)), kNearest);
        return _mm512_fnmadd_pd(_mm512_set1_pd(period), n, d);
      };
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

}  // namespace cascade::detail
