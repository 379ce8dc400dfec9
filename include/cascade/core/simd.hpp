#pragma once
/// \file A minimal SIMD vector of doubles, so that one templated kernel serves as its own
/// scalar twin: instantiated with `double` it is the scalar code, with `simd::Vec` it runs
/// kLanes independent problems at once. Only operations that round exactly like their scalar
/// counterparts are offered (+ - * / sqrt, min, max, compare, select, and fused multiply-add
/// as an explicit call: std::fma in the scalar code, the FMA instruction in the vector code),
/// so the scalar and the SIMD results agree bit for bit. Code using this must be compiled
/// with -ffp-contract=off, so that the compiler fuses nothing on its own.
///
/// AVX-512 gives 8 lanes, AVX2 4 lanes; other targets fall back to 4 scalar lanes in a
/// struct (correct, not fast). `simd::Vec` is the compile-time target's; the kernels chosen at
/// run time (core/simd_targets.hpp) instantiate the same vocabulary once per target.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cascade/core/hd.hpp"

#if defined(__x86_64__) || defined(__i386__)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
// GCC 12 reports false "uninitialized" warnings inside its own AVX-512 headers.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#else
#include <immintrin.h>
#endif
#endif

// The compile-time target: what -march gives every translation unit (the kernels dispatched at
// run time have their own, core/simd_targets.hpp).
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512DQ__)
#define CASCADE_SIMD_COMPILED_LANES 2
#elif defined(__AVX2__) && defined(__FMA__)
#define CASCADE_SIMD_COMPILED_LANES 1
#else
#define CASCADE_SIMD_COMPILED_LANES 0
#endif

namespace cascade::simd {

#define CASCADE_LANES CASCADE_SIMD_COMPILED_LANES
#include "cascade/core/simd_lanes.inl"
#undef CASCADE_LANES

}  // namespace cascade::simd
