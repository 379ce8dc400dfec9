#pragma once
/// \file The SIMD targets chosen at run time. One binary, built for the x86-64 baseline, holds
/// its SIMD kernels once per target (scalar, AVX2 + FMA, AVX-512), each compiled for that
/// target only, and calls the best the CPU runs — or the one CASCADE_SIMD=avx512|avx2|scalar
/// names, if the CPU runs it (tests and comparisons force a lower one).
///
/// How a kernel is compiled per target (docs/architecture.md, "SIMD targets"): its source is an
/// .inl file without a guard, included once per target inside that target's namespace
/// (`cascade::simd_scalar`, `cascade::simd_avx2`, `cascade::simd_avx512`) between
/// CASCADE_SIMD_TARGET_BEGIN(...) and CASCADE_SIMD_TARGET_END: GCC's target pragma compiles every
/// function defined there for the target, and the namespace keeps each target's functions and
/// template instantiations apart (no symbol shared between targets, so the linker cannot mix
/// them). Standard headers are included before, outside any region (compiled for the baseline).
/// Each region sees CASCADE_LANES (0, 1, 2) and its own `simd::Vec` (core/simd_lanes.inl).

#include <optional>
#include <string_view>
#include <vector>

namespace cascade::simd {

enum class Target : int { scalar = 0, avx2 = 1, avx512 = 2 };

/// "scalar", "avx2", "avx512".
[[nodiscard]] const char* target_name(Target t);
[[nodiscard]] std::optional<Target> parse_target(std::string_view name);

/// The targets compiled into this binary that this CPU runs, lowest first.
[[nodiscard]] std::vector<Target> supported_targets();

/// The target the kernels use: the best supported one, or CASCADE_SIMD's (read at the first
/// call). Throws cascade::Error naming CASCADE_SIMD when it names no target or one this CPU
/// does not run.
[[nodiscard]] Target active_target();

/// Forces the target (tests, benchmarks); throws cascade::Error if the CPU does not run it.
void set_active_target(Target t);

/// Calls f(std::integral_constant<Target, T>) for the active target: one switch per call.
template <class F>
decltype(auto) with_active_target(F&& f);

}  // namespace cascade::simd

// ---- regions of per-target code ------------------------------------------------------------
#if defined(CASCADE_SIMD_DISPATCH) && CASCADE_SIMD_DISPATCH
// The ISA of each target: x86-64-v3 for AVX2, x86-64-v4 (its AVX-512 subsets) for AVX-512.
// Added to what -march gives: a native build on an AVX-512 machine may use AVX-512 encodings in
// its AVX2 region too ("no-avx512f" would make GCC's own intrinsics uninlinable there); the
// portable binary (x86-64-v2) holds exactly these sets.
#define CASCADE_SIMD_ISA_avx2 "avx2,fma,bmi,bmi2,lzcnt,popcnt,f16c,movbe"
#define CASCADE_SIMD_ISA_avx512 "avx2,fma,bmi,bmi2,lzcnt,popcnt,f16c,movbe,avx512f,avx512vl,avx512dq,avx512bw,avx512cd"
#define CASCADE_SIMD_PRAGMA(x) _Pragma(#x)
#define CASCADE_SIMD_TARGET_PUSH(isa) CASCADE_SIMD_PRAGMA(GCC push_options) CASCADE_SIMD_PRAGMA(GCC target(isa))
#define CASCADE_SIMD_TARGET_POP CASCADE_SIMD_PRAGMA(GCC pop_options)
#else
#define CASCADE_SIMD_TARGET_PUSH(isa)
#define CASCADE_SIMD_TARGET_POP
#endif

#include <type_traits>

#include "cascade/core/simd.hpp"

namespace cascade::simd {

/// Whether this binary holds per-target kernels (CASCADE_SIMD_DISPATCH, GCC on x86-64); without,
/// only the compile-time target exists.
#if defined(CASCADE_SIMD_DISPATCH) && CASCADE_SIMD_DISPATCH
inline constexpr bool kDispatch = true;
#else
inline constexpr bool kDispatch = false;
#endif

template <class F>
decltype(auto) with_active_target(F&& f) {
  if constexpr (kDispatch) {
    switch (active_target()) {
      case Target::avx512: return f(std::integral_constant<Target, Target::avx512>{});
      case Target::avx2: return f(std::integral_constant<Target, Target::avx2>{});
      case Target::scalar: break;
    }
    return f(std::integral_constant<Target, Target::scalar>{});
  } else {
    return f(std::integral_constant<Target, static_cast<Target>(CASCADE_SIMD_COMPILED_LANES)>{});  // simd.hpp's choice
  }
}

}  // namespace cascade::simd
