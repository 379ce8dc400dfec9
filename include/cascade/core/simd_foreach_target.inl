// Includes the file CASCADE_SIMD_KERNELS once per SIMD target this build holds, each time with
//   CASCADE_LANES        0 (scalar), 1 (AVX2 + FMA), 2 (AVX-512): which simd::Vec
//   CASCADE_SIMD_NS      simd_scalar, simd_avx2, simd_avx512: the namespace to open in cascade
//   CASCADE_SIMD_TARGET  cascade::simd::Target::scalar, ::avx2, ::avx512
// and every function it defines compiled for that target (core/simd_targets.hpp). Without
// dispatch (CASCADE_SIMD_DISPATCH off, or not GCC on x86-64) only the compile-time target.
// Include the standard headers the kernels need before this, never inside.
#if !defined(CASCADE_SIMD_KERNELS)
#error "define CASCADE_SIMD_KERNELS (the .inl to include per target) before including simd_foreach_target.inl"
#endif

#if defined(CASCADE_SIMD_DISPATCH) && CASCADE_SIMD_DISPATCH

#define CASCADE_LANES 0
#define CASCADE_SIMD_NS simd_scalar
#define CASCADE_SIMD_TARGET ::cascade::simd::Target::scalar
#include CASCADE_SIMD_KERNELS
#undef CASCADE_LANES
#undef CASCADE_SIMD_NS
#undef CASCADE_SIMD_TARGET

CASCADE_SIMD_TARGET_PUSH(CASCADE_SIMD_ISA_avx2)
#define CASCADE_LANES 1
#define CASCADE_SIMD_NS simd_avx2
#define CASCADE_SIMD_TARGET ::cascade::simd::Target::avx2
#include CASCADE_SIMD_KERNELS
#undef CASCADE_LANES
#undef CASCADE_SIMD_NS
#undef CASCADE_SIMD_TARGET
CASCADE_SIMD_TARGET_POP

CASCADE_SIMD_TARGET_PUSH(CASCADE_SIMD_ISA_avx512)
#define CASCADE_LANES 2
#define CASCADE_SIMD_NS simd_avx512
#define CASCADE_SIMD_TARGET ::cascade::simd::Target::avx512
#include CASCADE_SIMD_KERNELS
#undef CASCADE_LANES
#undef CASCADE_SIMD_NS
#undef CASCADE_SIMD_TARGET
CASCADE_SIMD_TARGET_POP

#else  // the compile-time target only

#define CASCADE_LANES CASCADE_SIMD_COMPILED_LANES
#if CASCADE_SIMD_COMPILED_LANES == 2
#define CASCADE_SIMD_NS simd_avx512
#define CASCADE_SIMD_TARGET ::cascade::simd::Target::avx512
#elif CASCADE_SIMD_COMPILED_LANES == 1
#define CASCADE_SIMD_NS simd_avx2
#define CASCADE_SIMD_TARGET ::cascade::simd::Target::avx2
#else
#define CASCADE_SIMD_NS simd_scalar
#define CASCADE_SIMD_TARGET ::cascade::simd::Target::scalar
#endif
#include CASCADE_SIMD_KERNELS
#undef CASCADE_LANES
#undef CASCADE_SIMD_NS
#undef CASCADE_SIMD_TARGET

#endif
#undef CASCADE_SIMD_KERNELS
