#pragma once
/// \file `cascade bench render`: seconds to draw one picture of N particles (random in a unit
/// cube, radius half their mean spacing) in a style, median of --repeat.

#include <cstdint>
#include <string>

namespace cascade::bench {

struct RenderBenchOptions {
  std::size_t n = 100'000;
  std::string style = "spheres";  ///< spheres | fire | water
  int width = 1280, height = 720;
  int repeat = 3;
  int threads = 0;
};

struct RenderBenchResult {
  std::size_t n = 0;
  std::string style;
  int width = 0, height = 0, threads = 0;
  double seconds_per_frame = 0;  ///< median
};

[[nodiscard]] RenderBenchResult run_render_bench(const RenderBenchOptions& options);
[[nodiscard]] std::string to_json(const RenderBenchResult& result);
[[nodiscard]] std::string to_text(const RenderBenchResult& result);

}  // namespace cascade::bench
