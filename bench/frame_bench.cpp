#include "frame_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "cascade/core/atomic_file.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/io/dem_output.hpp"

namespace cascade::bench {

namespace {

// Spheres on a jittered lattice, slightly overlapping, with random velocities and spins, after
// one step: every field of the frame is as noisy as a flowing granulate's (a resting lattice
// would compress far better than real frames).
DemSystem::State noisy_state(std::size_t n) {
  Material m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = 5e7;
  m.poisson_ratio = 0.25;
  m.restitution = 0.5;
  m.friction = 0.5;
  const std::size_t side = static_cast<std::size_t>(std::ceil(std::cbrt(double(n))));
  const double r = 1e-3, spacing = 1.95 * r;
  DemSettings s;
  s.dt = 1e-7;
  s.gravity = {0, 0, -9.81};
  s.materials = {m};
  s.domain = {{-spacing, -spacing, -spacing}, {spacing * double(side + 1), spacing * double(side + 1), spacing * double(side + 1)}};
  Random rng(7);
  Particles p;
  for (std::size_t i = 0; i < n; ++i) {
    const double at[3] = {double(i % side), double((i / side) % side), double(i / (side * side))};
    Vec3 x, v, w;
    for (int a = 0; a < 3; ++a) {
      x[a] = spacing * at[a] + rng.uniform(-0.02, 0.02) * r;
      v[a] = rng.uniform(-0.5, 0.5);
      w[a] = rng.uniform(-50.0, 50.0);
    }
    p.add(static_cast<std::uint32_t>(i), r * rng.uniform(0.9, 1.0), m, 0, x, v, w);
  }
  DemSystem sys(s, p);
  sys.step();
  return sys.state();
}

// The arrays of a binary sphere frame, uncompressed, in its types, synced to the disk.
std::size_t write_raw(const std::string& path, const DemSystem::State& state) {
  const Particles& p = state.particles;
  const std::size_t n = p.size();
  std::vector<float> f32(3 * n);
  std::vector<std::int64_t> i64(n);
  AtomicFile file(path, true);
  std::FILE* f = file.get();
  std::size_t bytes = 0;
  auto put = [&](const void* data, std::size_t size) { bytes += std::fwrite(data, 1, size, f); };
  for (const auto* a : {&p.x, &p.y, &p.z}) put(a->data(), n * sizeof(double));
  put(p.id.data(), n * sizeof(std::uint32_t));
  for (std::size_t i = 0; i < n; ++i) f32[i] = static_cast<float>(p.radius[i]);
  put(f32.data(), n * sizeof(float));
  for (int field = 0; field < 3; ++field) {
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) {
        const double v[3][3] = {{p.vx[i], p.vy[i], p.vz[i]}, {p.wx[i], p.wy[i], p.wz[i]}, {state.force(i)[0], state.force(i)[1], state.force(i)[2]}};
        f32[3 * i + static_cast<std::size_t>(c)] = static_cast<float>(v[field][c]);
      }
    put(f32.data(), 3 * n * sizeof(float));
  }
  put(p.material.data(), n * sizeof(std::int32_t));
  for (int k = 0; k < 2; ++k) {
    for (std::size_t i = 0; i < n; ++i) i64[i] = static_cast<std::int64_t>(i + static_cast<std::size_t>(k));
    put(i64.data(), n * sizeof(std::int64_t));
  }
  file.commit();
  return bytes;
}

template <class F>
double seconds(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

FrameBenchResult run_frame_bench(const FrameBenchOptions& o) {
  if (o.n == 0 || o.repeat < 1) throw Error("bench frames: --n and --repeat must be at least 1");
  if (o.threads > 0) set_thread_count(o.threads);
  const DemSystem::State state = noisy_state(o.n);
  namespace fs = std::filesystem;
  const fs::path bin = fs::path(o.dir) / "cascade-bench-binary", txt = fs::path(o.dir) / "cascade-bench-ascii";
  fs::create_directories(bin);
  fs::create_directories(txt);
  FrameBenchResult r;
  r.n = o.n;
  r.threads = thread_count();
  std::vector<double> raw, binary, ascii;
  std::string name;
  for (int k = 0; k < o.repeat; ++k) {
    raw.push_back(seconds([&] { r.raw_bytes = write_raw((bin / "raw.bin").string(), state); }));
    binary.push_back(seconds([&] { name = write_particles_vtp(bin.string(), state, nullptr, VtkFormat::binary); }));
    ascii.push_back(seconds([&] { (void)write_particles_vtp(txt.string(), state, nullptr, VtkFormat::ascii); }));
  }
  r.binary_bytes = fs::file_size(bin / name);
  r.ascii_bytes = fs::file_size(txt / name);
  r.raw_seconds = median(raw), r.binary_seconds = median(binary), r.ascii_seconds = median(ascii);
  fs::remove_all(bin);
  fs::remove_all(txt);
  return r;
}

std::string to_json(const FrameBenchResult& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"n\": %zu, \"threads\": %d, \"raw_seconds\": %.6g, \"binary_seconds\": %.6g, \"ascii_seconds\": %.6g, "
                "\"raw_bytes\": %zu, \"binary_bytes\": %zu, \"ascii_bytes\": %zu}",
                r.n, r.threads, r.raw_seconds, r.binary_seconds, r.ascii_seconds, r.raw_bytes, r.binary_bytes, r.ascii_bytes);
  return buf;
}

std::string to_text(const FrameBenchResult& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "frame benchmark: %zu spheres, %d thread(s), medians\n"
                "  raw bytes  %8.3f s  %7.1f MB\n"
                "  binary     %8.3f s  %7.1f MB  (%.2fx the raw time, %.2f of the ASCII size)\n"
                "  ascii      %8.3f s  %7.1f MB\n",
                r.n, r.threads, r.raw_seconds, 1e-6 * double(r.raw_bytes), r.binary_seconds, 1e-6 * double(r.binary_bytes),
                r.binary_seconds / r.raw_seconds, double(r.binary_bytes) / double(r.ascii_bytes), r.ascii_seconds,
                1e-6 * double(r.ascii_bytes));
  return buf;
}

}  // namespace cascade::bench
