// The lane types of one SIMD target, included (without a guard) into the namespace of that
// target: `simd` of the compile-time target by core/simd.hpp, and `simd` inside each
// dispatched target's namespace by core/simd_targets.hpp's regions. CASCADE_LANES picks the
// instructions: 2 AVX-512 (8 lanes), 1 AVX2 + FMA (4 lanes), 0 four scalar lanes in a struct.
// The includer has included <cmath>, <cstddef>, <cstdint>, core/hd.hpp and (x86) <immintrin.h>. The
// operators are free functions, not hidden friends: GCC's target pragma does not reach a
// friend defined inside its class.

// ---- scalar overloads: the same vocabulary for `double`, also in device code (core/hd.hpp) ---
CASCADE_HD inline double select(bool m, double a, double b) { return m ? a : b; }
CASCADE_HD inline double vmin(double a, double b) { return a < b ? a : b; }  // the x86 minpd rule
CASCADE_HD inline double vmax(double a, double b) { return a > b ? a : b; }
CASCADE_HD inline double vsqrt(double a) { return std::sqrt(a); }
CASCADE_HD inline bool any(bool m) { return m; }
CASCADE_HD inline double fmadd(double a, double b, double c) { return std::fma(a, b, c); }   ///< a·b + c
CASCADE_HD inline double fmsub(double a, double b, double c) { return std::fma(a, b, -c); }  ///< a·b − c
/// base[idx[lane]] for the lanes in m, 0 elsewhere: masked lanes are not dereferenced, but all
/// kLanes indices must be readable.
CASCADE_HD inline double gather(const double* base, const std::uint32_t* idx, bool m) { return m ? base[*idx] : 0.0; }
/// The sum of the lanes, in a fixed order.
CASCADE_HD inline double reduce_add(double a) { return a; }
/// Round to the nearest integer, ties to even (as std::nearbyint in the default mode).
CASCADE_HD inline double vround(double a) { return std::nearbyint(a); }
/// Round down to an integer (std::floor; the round-down instruction in the Vec versions).
CASCADE_HD inline double vfloor(double a) { return std::floor(a); }
/// Whether the sign bit is set (-0.0 included): a flag a stored value can carry.
CASCADE_HD inline bool sign_set(double a) { return std::signbit(a); }
/// The cube root, lane by lane std::cbrt itself (no instruction rounds it: the Vec versions
/// call the same function per lane, so the bits agree).
CASCADE_HD inline double vcbrt(double a) { return std::cbrt(a); }

/// base[idx[l]] for every lane of V (no mask: all are read), where the gather instruction is
/// slower than plain loads (each target's specialisation says when).
template <class V>
V load_lanes(const double* base, const std::uint32_t* idx);

#if CASCADE_LANES == 2

struct Mask {
  __mmask8 m;
};
inline Mask operator&(Mask a, Mask b) { return {static_cast<__mmask8>(a.m & b.m)}; }
inline Mask operator|(Mask a, Mask b) { return {static_cast<__mmask8>(a.m | b.m)}; }
inline Mask operator!(Mask a) { return {static_cast<__mmask8>(~a.m)}; }

struct Vec {
  static constexpr std::size_t kLanes = 8;
  __m512d v;
  Vec() = default;
  Vec(double s) : v(_mm512_set1_pd(s)) {}  // NOLINT: broadcasts, as a scalar would convert
  explicit Vec(__m512d x) : v(x) {}
  static Vec load(const double* p) { return Vec(_mm512_load_pd(p)); }
  void store(double* p) const { _mm512_store_pd(p, v); }
  static Vec loadu(const double* p) { return Vec(_mm512_loadu_pd(p)); }  // any alignment
  void storeu(double* p) const { _mm512_storeu_pd(p, v); }
  static Vec loadu_floats(const float* p) { return Vec(_mm512_cvtps_pd(_mm256_loadu_ps(p))); }  // exact widening
};
inline Vec operator+(Vec a, Vec b) { return Vec(_mm512_add_pd(a.v, b.v)); }
inline Vec operator-(Vec a, Vec b) { return Vec(_mm512_sub_pd(a.v, b.v)); }
inline Vec operator*(Vec a, Vec b) { return Vec(_mm512_mul_pd(a.v, b.v)); }
inline Vec operator/(Vec a, Vec b) { return Vec(_mm512_div_pd(a.v, b.v)); }
inline Vec operator-(Vec a) { return Vec(_mm512_sub_pd(_mm512_setzero_pd(), a.v)); }
inline Mask operator<(Vec a, Vec b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask operator<=(Vec a, Vec b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_LE_OQ)}; }
inline Mask operator>(Vec a, Vec b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ)}; }
inline Mask operator>=(Vec a, Vec b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_GE_OQ)}; }
inline Mask operator==(Vec a, Vec b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_EQ_OQ)}; }
inline Mask operator!=(Vec a, Vec b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_NEQ_UQ)}; }
inline Vec select(Mask m, Vec a, Vec b) { return Vec(_mm512_mask_blend_pd(m.m, b.v, a.v)); }
inline Vec vmin(Vec a, Vec b) { return Vec(_mm512_min_pd(a.v, b.v)); }
inline Vec vmax(Vec a, Vec b) { return Vec(_mm512_max_pd(a.v, b.v)); }
inline Vec vsqrt(Vec a) { return Vec(_mm512_sqrt_pd(a.v)); }
inline bool any(Mask m) { return m.m != 0; }
inline unsigned bits(Mask m) { return m.m; }
inline Vec fmadd(Vec a, Vec b, Vec c) { return Vec(_mm512_fmadd_pd(a.v, b.v, c.v)); }
inline Vec fmsub(Vec a, Vec b, Vec c) { return Vec(_mm512_fmsub_pd(a.v, b.v, c.v)); }
inline Vec gather(const double* base, const std::uint32_t* idx, Mask m) {
  const __m256i i = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx));  // masked lanes are not used
  return Vec(_mm512_mask_i32gather_pd(_mm512_setzero_pd(), m.m, i, base, 8));
}
/// Every lane's base[idx[l]] as eight loads and shuffles (AVX2's below says why; +1 % a DEM step,
/// +11 % the spring-mass contacts here).
template <>
inline Vec load_lanes<Vec>(const double* base, const std::uint32_t* idx) {
  const auto pair = [&](int l) { return _mm_loadh_pd(_mm_load_sd(base + idx[l]), base + idx[l + 1]); };
  const __m256d lo = _mm256_insertf128_pd(_mm256_castpd128_pd256(pair(0)), pair(2), 1);
  const __m256d hi = _mm256_insertf128_pd(_mm256_castpd128_pd256(pair(4)), pair(6), 1);
  return Vec(_mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1));
}
inline Vec vround(Vec a) { return Vec(_mm512_roundscale_pd(a.v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)); }
inline Vec vfloor(Vec a) { return Vec(_mm512_roundscale_pd(a.v, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC)); }
inline double reduce_add(Vec a) {
  alignas(64) double x[8];
  a.store(x);
  return ((x[0] + x[1]) + (x[2] + x[3])) + ((x[4] + x[5]) + (x[6] + x[7]));
}
inline Mask sign_set(Vec a) { return {_mm512_cmplt_epi64_mask(_mm512_castpd_si512(a.v), _mm512_setzero_si512())}; }

#elif CASCADE_LANES == 1

struct Mask {
  __m256d m;
};
inline Mask operator&(Mask a, Mask b) { return {_mm256_and_pd(a.m, b.m)}; }
inline Mask operator|(Mask a, Mask b) { return {_mm256_or_pd(a.m, b.m)}; }
inline Mask operator!(Mask a) {
  return {_mm256_xor_pd(a.m, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)))};
}

struct Vec {
  static constexpr std::size_t kLanes = 4;
  __m256d v;
  Vec() = default;
  Vec(double s) : v(_mm256_set1_pd(s)) {}  // NOLINT: broadcasts, as a scalar would convert
  explicit Vec(__m256d x) : v(x) {}
  static Vec load(const double* p) { return Vec(_mm256_load_pd(p)); }
  void store(double* p) const { _mm256_store_pd(p, v); }
  static Vec loadu(const double* p) { return Vec(_mm256_loadu_pd(p)); }  // any alignment
  void storeu(double* p) const { _mm256_storeu_pd(p, v); }
  static Vec loadu_floats(const float* p) { return Vec(_mm256_cvtps_pd(_mm_loadu_ps(p))); }  // exact widening
};
inline Vec operator+(Vec a, Vec b) { return Vec(_mm256_add_pd(a.v, b.v)); }
inline Vec operator-(Vec a, Vec b) { return Vec(_mm256_sub_pd(a.v, b.v)); }
inline Vec operator*(Vec a, Vec b) { return Vec(_mm256_mul_pd(a.v, b.v)); }
inline Vec operator/(Vec a, Vec b) { return Vec(_mm256_div_pd(a.v, b.v)); }
inline Vec operator-(Vec a) { return Vec(_mm256_sub_pd(_mm256_setzero_pd(), a.v)); }
inline Mask operator<(Vec a, Vec b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask operator<=(Vec a, Vec b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LE_OQ)}; }
inline Mask operator>(Vec a, Vec b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GT_OQ)}; }
inline Mask operator>=(Vec a, Vec b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GE_OQ)}; }
inline Mask operator==(Vec a, Vec b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_EQ_OQ)}; }
inline Mask operator!=(Vec a, Vec b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_NEQ_UQ)}; }
inline Vec select(Mask m, Vec a, Vec b) { return Vec(_mm256_blendv_pd(b.v, a.v, m.m)); }
inline Vec vmin(Vec a, Vec b) { return Vec(_mm256_min_pd(a.v, b.v)); }
inline Vec vmax(Vec a, Vec b) { return Vec(_mm256_max_pd(a.v, b.v)); }
inline Vec vsqrt(Vec a) { return Vec(_mm256_sqrt_pd(a.v)); }
inline bool any(Mask m) { return _mm256_movemask_pd(m.m) != 0; }
inline unsigned bits(Mask m) { return static_cast<unsigned>(_mm256_movemask_pd(m.m)); }
inline Vec fmadd(Vec a, Vec b, Vec c) { return Vec(_mm256_fmadd_pd(a.v, b.v, c.v)); }
inline Vec fmsub(Vec a, Vec b, Vec c) { return Vec(_mm256_fmsub_pd(a.v, b.v, c.v)); }
inline Vec gather(const double* base, const std::uint32_t* idx, Mask m) {
  const __m128i i = _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx));  // masked lanes are not used
  return Vec(_mm256_mask_i32gather_pd(_mm256_setzero_pd(), base, i, m.m, 8));
}
/// Every lane's base[idx[l]] as four loads and two shuffles: faster than the gather instruction,
/// which AMD's cores run as microcode, in the DEM contact batch (+4 % a DEM step) and the
/// spring-mass contacts (+15 %), slower in the SPH loops (-38 %): measured on Zen 5, hence a name
/// of its own and not gather's full-mask case.
template <>
inline Vec load_lanes<Vec>(const double* base, const std::uint32_t* idx) {
  const __m128d lo = _mm_loadh_pd(_mm_load_sd(base + idx[0]), base + idx[1]);
  const __m128d hi = _mm_loadh_pd(_mm_load_sd(base + idx[2]), base + idx[3]);
  return Vec(_mm256_insertf128_pd(_mm256_castpd128_pd256(lo), hi, 1));
}
inline Vec vround(Vec a) { return Vec(_mm256_round_pd(a.v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)); }
inline Vec vfloor(Vec a) { return Vec(_mm256_round_pd(a.v, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC)); }
inline double reduce_add(Vec a) {
  alignas(32) double x[4];
  a.store(x);
  return (x[0] + x[1]) + (x[2] + x[3]);
}
inline Mask sign_set(Vec a) {
  return {_mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_setzero_si256(), _mm256_castpd_si256(a.v)))};
}

#else

struct Mask {
  bool m[4];
  friend Mask operator&(Mask a, Mask b) { return {{a.m[0] && b.m[0], a.m[1] && b.m[1], a.m[2] && b.m[2], a.m[3] && b.m[3]}}; }
  friend Mask operator|(Mask a, Mask b) { return {{a.m[0] || b.m[0], a.m[1] || b.m[1], a.m[2] || b.m[2], a.m[3] || b.m[3]}}; }
  friend Mask operator!(Mask a) { return {{!a.m[0], !a.m[1], !a.m[2], !a.m[3]}}; }
};
struct Vec {
  static constexpr std::size_t kLanes = 4;
  double v[4];
  Vec() = default;
  Vec(double s) : v{s, s, s, s} {}  // NOLINT
  static Vec load(const double* p) { return {p[0], p[1], p[2], p[3]}; }
  void store(double* p) const { for (int i = 0; i < 4; ++i) p[i] = v[i]; }
  static Vec loadu(const double* p) { return load(p); }
  void storeu(double* p) const { store(p); }
  static Vec loadu_floats(const float* p) { return {double(p[0]), double(p[1]), double(p[2]), double(p[3])}; }
  Vec(double a, double b, double c, double d) : v{a, b, c, d} {}
#define CASCADE_SIMD_OP(op)                                                                  \
  friend Vec operator op(Vec a, Vec b) {                                                     \
    return {a.v[0] op b.v[0], a.v[1] op b.v[1], a.v[2] op b.v[2], a.v[3] op b.v[3]};         \
  }
  CASCADE_SIMD_OP(+) CASCADE_SIMD_OP(-) CASCADE_SIMD_OP(*) CASCADE_SIMD_OP(/)
#undef CASCADE_SIMD_OP
  friend Vec operator-(Vec a) { return {-a.v[0], -a.v[1], -a.v[2], -a.v[3]}; }
#define CASCADE_SIMD_CMP(op)                                                                 \
  friend Mask operator op(Vec a, Vec b) {                                                    \
    return {{a.v[0] op b.v[0], a.v[1] op b.v[1], a.v[2] op b.v[2], a.v[3] op b.v[3]}};       \
  }
  CASCADE_SIMD_CMP(<) CASCADE_SIMD_CMP(<=) CASCADE_SIMD_CMP(>) CASCADE_SIMD_CMP(>=)
  CASCADE_SIMD_CMP(==) CASCADE_SIMD_CMP(!=)
#undef CASCADE_SIMD_CMP
};
inline Vec select(Mask m, Vec a, Vec b) {
  return {m.m[0] ? a.v[0] : b.v[0], m.m[1] ? a.v[1] : b.v[1], m.m[2] ? a.v[2] : b.v[2], m.m[3] ? a.v[3] : b.v[3]};
}
inline Vec vmin(Vec a, Vec b) { return select(a < b, a, b); }
inline Vec vmax(Vec a, Vec b) { return select(a > b, a, b); }
inline Vec vsqrt(Vec a) { return {std::sqrt(a.v[0]), std::sqrt(a.v[1]), std::sqrt(a.v[2]), std::sqrt(a.v[3])}; }
inline bool any(Mask m) { return m.m[0] || m.m[1] || m.m[2] || m.m[3]; }
inline Vec fmadd(Vec a, Vec b, Vec c) {
  return {std::fma(a.v[0], b.v[0], c.v[0]), std::fma(a.v[1], b.v[1], c.v[1]), std::fma(a.v[2], b.v[2], c.v[2]),
          std::fma(a.v[3], b.v[3], c.v[3])};
}
inline Vec fmsub(Vec a, Vec b, Vec c) { return fmadd(a, b, -c); }
inline unsigned bits(Mask m) { return unsigned(m.m[0]) | unsigned(m.m[1]) << 1 | unsigned(m.m[2]) << 2 | unsigned(m.m[3]) << 3; }
inline Vec gather(const double* base, const std::uint32_t* idx, Mask m) {
  return {m.m[0] ? base[idx[0]] : 0.0, m.m[1] ? base[idx[1]] : 0.0, m.m[2] ? base[idx[2]] : 0.0,
          m.m[3] ? base[idx[3]] : 0.0};
}
template <>
inline Vec load_lanes<Vec>(const double* base, const std::uint32_t* idx) {
  return {base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]};
}
inline double reduce_add(Vec a) { return (a.v[0] + a.v[1]) + (a.v[2] + a.v[3]); }
inline Vec vround(Vec a) { return {std::nearbyint(a.v[0]), std::nearbyint(a.v[1]), std::nearbyint(a.v[2]), std::nearbyint(a.v[3])}; }
inline Vec vfloor(Vec a) { return {std::floor(a.v[0]), std::floor(a.v[1]), std::floor(a.v[2]), std::floor(a.v[3])}; }
inline Mask sign_set(Vec a) {
  return {{std::signbit(a.v[0]), std::signbit(a.v[1]), std::signbit(a.v[2]), std::signbit(a.v[3])}};
}

#endif

inline Vec vcbrt(Vec a) {
  alignas(64) double x[Vec::kLanes];
  a.store(x);
  for (double& v : x) v = std::cbrt(v);
  return Vec::load(x);
}

// ---- eight lanes on every target ----------------------------------------------------------
// Vec8 is Vec itself with AVX-512 and two Vecs (lanes 0-3, 4-7) otherwise. A sum over a
// neighbour list taken eight partners at a time and closed by reduce_add's fixed tree has the
// same bits on every target (the SPH sums; the spring-mass lane groups are eight wide too).
#if CASCADE_LANES == 2
using Vec8 = Vec;
using Mask8 = Mask;
#else
struct Mask8 {
  Mask lo, hi;
};
inline Mask8 operator&(Mask8 a, Mask8 b) { return {a.lo & b.lo, a.hi & b.hi}; }
inline Mask8 operator|(Mask8 a, Mask8 b) { return {a.lo | b.lo, a.hi | b.hi}; }
inline Mask8 operator!(Mask8 a) { return {!a.lo, !a.hi}; }
struct Vec8 {
  static constexpr std::size_t kLanes = 8;
  Vec lo, hi;
  Vec8() = default;
  Vec8(double s) : lo(s), hi(s) {}  // NOLINT: broadcasts, as a scalar would convert
  Vec8(Vec a, Vec b) : lo(a), hi(b) {}
  static Vec8 load(const double* p) { return {Vec::load(p), Vec::load(p + 4)}; }
  void store(double* p) const { lo.store(p), hi.store(p + 4); }
};
inline Vec8 operator+(Vec8 a, Vec8 b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline Vec8 operator-(Vec8 a, Vec8 b) { return {a.lo - b.lo, a.hi - b.hi}; }
inline Vec8 operator*(Vec8 a, Vec8 b) { return {a.lo * b.lo, a.hi * b.hi}; }
inline Vec8 operator/(Vec8 a, Vec8 b) { return {a.lo / b.lo, a.hi / b.hi}; }
inline Vec8 operator-(Vec8 a) { return {-a.lo, -a.hi}; }
inline Mask8 operator<(Vec8 a, Vec8 b) { return {a.lo < b.lo, a.hi < b.hi}; }
inline Mask8 operator<=(Vec8 a, Vec8 b) { return {a.lo <= b.lo, a.hi <= b.hi}; }
inline Mask8 operator>(Vec8 a, Vec8 b) { return {a.lo > b.lo, a.hi > b.hi}; }
inline Mask8 operator>=(Vec8 a, Vec8 b) { return {a.lo >= b.lo, a.hi >= b.hi}; }
inline Vec8 select(Mask8 m, Vec8 a, Vec8 b) { return {select(m.lo, a.lo, b.lo), select(m.hi, a.hi, b.hi)}; }
inline Vec8 vmin(Vec8 a, Vec8 b) { return {vmin(a.lo, b.lo), vmin(a.hi, b.hi)}; }
inline Vec8 vmax(Vec8 a, Vec8 b) { return {vmax(a.lo, b.lo), vmax(a.hi, b.hi)}; }
inline Vec8 vsqrt(Vec8 a) { return {vsqrt(a.lo), vsqrt(a.hi)}; }
inline Vec8 vround(Vec8 a) { return {vround(a.lo), vround(a.hi)}; }
inline bool any(Mask8 m) { return any(m.lo | m.hi); }
inline Vec8 gather(const double* base, const std::uint32_t* idx, Mask8 m) {
  return {gather(base, idx, m.lo), gather(base, idx + 4, m.hi)};
}
template <>
inline Vec8 load_lanes<Vec8>(const double* base, const std::uint32_t* idx) {
  return {load_lanes<Vec>(base, idx), load_lanes<Vec>(base, idx + 4)};
}
/// AVX-512's tree: ((x0 + x1) + (x2 + x3)) + ((x4 + x5) + (x6 + x7)).
inline double reduce_add(Vec8 a) { return reduce_add(a.lo) + reduce_add(a.hi); }
#endif

/// The mask type of a lane type: `bool` for `double`, `Mask` for `Vec`, `Mask8` for `Vec8`.
template <class V>
using mask_t = decltype(V{} < V{});

/// The lanes below n, for the tail of a loop: first_lanes<V>(n).
template <class V>
mask_t<V> first_lanes(std::size_t n);
template <>
inline bool first_lanes<double>(std::size_t n) { return n > 0; }
template <>
inline Mask first_lanes<Vec>(std::size_t n) {
#if CASCADE_LANES == 2
  return {static_cast<__mmask8>(n >= 8 ? 0xFFu : (1u << n) - 1u)};
#elif CASCADE_LANES == 1
  return {_mm256_cmp_pd(_mm256_setr_pd(0, 1, 2, 3), _mm256_set1_pd(static_cast<double>(n)), _CMP_LT_OQ)};
#else
  return {{n > 0, n > 1, n > 2, n > 3}};
#endif
}
#if CASCADE_LANES != 2
template <>
inline Mask8 first_lanes<Vec8>(std::size_t n) {
  return {first_lanes<Vec>(n), first_lanes<Vec>(n > 4 ? n - 4 : 0)};
}
#endif

