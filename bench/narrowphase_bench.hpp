#pragma once
/// \file `cascade bench narrowphase`: triangle-pair distance methods, scalar and SIMD, on one
/// core, side by side with FCL's TriangleDistance::triDistance on the same pairs — runtime,
/// pairs per second, MFLOP/s from the counted flop model (flop_count.hpp) and the miss rate:
/// contacts (distance < ε) the exact method finds and a method misses.

#include <cstdint>
#include <string>
#include <vector>

namespace cascade::bench {

struct NarrowphaseBenchOptions {
  std::size_t n = 1'000'000;       ///< generated pairs (ignored with pairs_file)
  std::string kind = "random";     ///< random | near-parallel | touching | intersecting | degenerate
  double scale = 1.0;              ///< size of the generated triangles
  std::string pairs_file;          ///< read pairs from this CSV instead
  std::string dump_file;           ///< write the first method's answers here
  std::string method = "all";      ///< exact | penalty | hybrid-pair | hybrid-batch | all
  std::string simd = "both";       ///< on | off | both
  double epsilon = 0.01;           ///< contact margin ε_A + ε_B, relative to `scale`
  int penalty_iterations = 6;
  unsigned batch_threshold = 0;    ///< hybrid-batch: more failures than this rerun the batch
  int repeat = 3;                  ///< timings are medians over this many runs
  std::uint64_t seed = 1;
};

struct MethodResult {
  std::string method;
  bool simd = false;
  double seconds = 0;
  double pairs_per_s = 0;
  double mflops = 0;
  double flops_per_pair = 0;
  double miss_rate = 0;            ///< missed contacts / contacts exact finds
  double max_abs_error = 0;        ///< against exact
  std::size_t penalty_failures = 0;
  std::size_t recomputed = 0;
};

struct NarrowphaseBenchResult {
  std::size_t pairs = 0;
  std::string source;               ///< the kind, or the pairs file
  double epsilon = 0;               ///< absolute contact margin
  std::size_t contacts = 0;         ///< pairs closer than ε by the exact method
  bool have_fcl = false;
  double fcl_seconds = 0;
  double fcl_pairs_per_s = 0;
  double fcl_max_abs_error = 0;     ///< FCL against our exact method
  unsigned simd_lanes = 0;
  std::vector<MethodResult> methods;
};

[[nodiscard]] NarrowphaseBenchResult run_narrowphase_bench(const NarrowphaseBenchOptions& options);
[[nodiscard]] std::string to_json(const NarrowphaseBenchResult& result);
[[nodiscard]] std::string to_text(const NarrowphaseBenchResult& result);

}  // namespace cascade::bench
