#include "cascade/core/simd_targets.hpp"

#include <atomic>
#include <cstdlib>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/simd.hpp"

namespace cascade::simd {

namespace {

// Whether the CPU (and the OS, which must save the wider registers: libgcc checks XCR0) runs
// each target's instructions — the same sets the regions are compiled for.
bool cpu_runs(Target t) {
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  const bool v3 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
                  __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("popcnt");
  switch (t) {
    case Target::scalar: return true;
    case Target::avx2: return v3;
    case Target::avx512:
      return v3 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512cd");
  }
  return false;
#else
  return t == Target::scalar;
#endif
}

// The targets this build holds: all three with dispatch, else the compile-time one.
bool compiled(Target t) {
  if constexpr (kDispatch) return true;
  return static_cast<int>(t) == CASCADE_SIMD_COMPILED_LANES;
}

Target from_environment() {
  std::vector<Target> can = supported_targets();
  const Target best = can.back();
  const char* env = std::getenv("CASCADE_SIMD");
  if (!env || !*env) return best;
  const auto wanted = parse_target(env);
  if (!wanted)
    throw Error(std::string("CASCADE_SIMD=") + std::string(env).substr(0, 40) + " is not one of: avx512, avx2, scalar");
  for (Target t : can)
    if (t == *wanted) return t;
  throw Error(std::string("CASCADE_SIMD=") + env + ": this " + (kDispatch ? "CPU" : "build") + " runs at most " +
              target_name(best));
}

std::atomic<int> g_active{-1};

}  // namespace

const char* target_name(Target t) {
  switch (t) {
    case Target::scalar: return "scalar";
    case Target::avx2: return "avx2";
    case Target::avx512: return "avx512";
  }
  return "scalar";
}

std::optional<Target> parse_target(std::string_view name) {
  if (name == "scalar") return Target::scalar;
  if (name == "avx2") return Target::avx2;
  if (name == "avx512") return Target::avx512;
  return std::nullopt;
}

std::vector<Target> supported_targets() {
  std::vector<Target> out;
  for (Target t : {Target::scalar, Target::avx2, Target::avx512})
    if (compiled(t) && cpu_runs(t)) out.push_back(t);
  if (out.empty()) out.push_back(static_cast<Target>(CASCADE_SIMD_COMPILED_LANES));  // a build for this CPU
  return out;
}

Target active_target() {
  int t = g_active.load(std::memory_order_relaxed);
  if (t < 0) {
    t = static_cast<int>(from_environment());
    g_active.store(t, std::memory_order_relaxed);
  }
  return static_cast<Target>(t);
}

void set_active_target(Target t) {
  for (Target s : supported_targets())
    if (s == t) {
      g_active.store(static_cast<int>(t), std::memory_order_relaxed);
      return;
    }
  throw Error(std::string("SIMD target ") + target_name(t) + " is not run by this " + (kDispatch ? "CPU" : "build"));
}

}  // namespace cascade::simd
