#pragma once
// `cascade bench frames`: the time and size of one sphere frame in each [output] format,
// against writing the same arrays' raw bytes (uncompressed, in the binary frame's types) to the
// same folder, each file synced to the disk. Repetitions interleave the three; medians.

#include <cstddef>
#include <string>

namespace cascade::bench {

struct FrameBenchOptions {
  std::size_t n = 1'000'000;
  int repeat = 3;
  int threads = 0;
  std::string dir = ".";  ///< where the files are written (and removed)
};

struct FrameBenchResult {
  std::size_t n = 0;
  int threads = 0;
  double raw_seconds = 0, binary_seconds = 0, ascii_seconds = 0;  ///< medians
  std::size_t raw_bytes = 0, binary_bytes = 0, ascii_bytes = 0;
};

[[nodiscard]] FrameBenchResult run_frame_bench(const FrameBenchOptions& options);
[[nodiscard]] std::string to_json(const FrameBenchResult& result);
[[nodiscard]] std::string to_text(const FrameBenchResult& result);

}  // namespace cascade::bench
