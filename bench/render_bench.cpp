#include "render_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/render/renderer.hpp"

namespace cascade::bench {

RenderBenchResult run_render_bench(const RenderBenchOptions& o) {
  if (o.n == 0 || o.repeat < 1) throw Error("bench render: --n and --repeat must be at least 1");
  if (o.threads > 0) set_thread_count(o.threads);
  render::Style style;
  if (o.style == "spheres") style = render::Style::kSpheres;
  else if (o.style == "fire") style = render::Style::kFire;
  else if (o.style == "water") style = render::Style::kWater;
  else throw Error("bench render: --style must be spheres, fire or water");
  Random rng(1);
  std::vector<double> x(o.n), y(o.n), z(o.n), t(o.n);
  for (std::size_t i = 0; i < o.n; ++i) x[i] = rng.uniform(), y[i] = rng.uniform(), z[i] = rng.uniform(), t[i] = 600 + 1200 * rng.uniform();
  render::Drawable d;
  d.x = x, d.y = y, d.z = z, d.scalar = t;
  d.uniform_radius = 0.5 / std::cbrt(double(o.n));
  const render::Camera camera = render::fit_camera({0, 0, 0}, {1, 1, 1}, double(o.width) / o.height);
  std::vector<double> times;
  for (int k = 0; k < o.repeat; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const render::Image img = render::render(d, style, camera, o.width, o.height);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (img.rgb.empty()) throw Error("bench render: empty picture");
  }
  std::sort(times.begin(), times.end());
  return {o.n, o.style, o.width, o.height, thread_count(), times[times.size() / 2]};
}

std::string to_json(const RenderBenchResult& r) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "{\"n\": %zu, \"style\": \"%s\", \"width\": %d, \"height\": %d, \"threads\": %d, "
                "\"seconds_per_frame\": %.6g}", r.n, r.style.c_str(), r.width, r.height, r.threads, r.seconds_per_frame);
  return buf;
}

std::string to_text(const RenderBenchResult& r) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "render benchmark: %zu particles, %s, %dx%d, %d thread(s): %.4f s per frame\n", r.n,
                r.style.c_str(), r.width, r.height, r.threads, r.seconds_per_frame);
  return buf;
}

}  // namespace cascade::bench
