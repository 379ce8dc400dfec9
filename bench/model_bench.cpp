#include "model_bench.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/generators.hpp"
#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/models/fire.hpp"
#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"
#include "cascade/models/vortex.hpp"

namespace cascade::bench {

namespace {

using models::ParticleSet;

// A cube of about n lattice points (side ceil(cbrt n), the last layer partly filled) with its
// lower corner at `corner`; `jitter` (fraction of the spacing) breaks the lattice's symmetry.
void cube(ParticleSet& p, std::size_t n, const Vec3& corner, double spacing, double jitter, std::uint64_t seed) {
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(double(n)) - 1e-9));
  Random rng(seed);
  for (std::size_t k = 0; p.size() < n; ++k)
    for (std::size_t j = 0; j < side && p.size() < n; ++j)
      for (std::size_t i = 0; i < side && p.size() < n; ++i)
        p.add(static_cast<std::uint32_t>(p.size()),
              {corner[0] + spacing * (double(i) + 0.5 + jitter * rng.uniform(-1, 1)),
               corner[1] + spacing * (double(j) + 0.5 + jitter * rng.uniform(-1, 1)), corner[2] + spacing * (double(k) + 0.5)},
              {0, 0, 0});
}

// The figures every model reports, from the timed seconds of o.steps steps.
template <class System>
void report(const System& sys, const ModelBenchOptions& o, double seconds, std::size_t n, ModelBenchResult& r) {
  r.seconds = seconds;
  r.n = n;
  r.steps = o.steps;
  r.dt = sys.settings().dt;
  r.particle_steps_per_s = double(r.n) * double(o.steps) / r.seconds;
  r.steps_per_s = double(o.steps) / r.seconds;
  r.bytes_per_particle = double(sys.memory_bytes()) / double(r.n);
}

// o.steps steps after `settle` untimed ones.
template <class System>
double timed_steps(System& sys, const ModelBenchOptions& o, std::uint64_t settle) {
  // (A system with advance() runs the steps in one call: on its step backend if it has one.)
  auto run = [&sys](std::uint64_t steps) {
    if constexpr (requires { sys.advance(steps); })
      sys.advance(steps);
    else
      for (std::uint64_t s = 0; s < steps; ++s) sys.step();
  };
  run(settle);
  const auto t0 = std::chrono::steady_clock::now();
  run(o.steps);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class System>
void time_steps(System& sys, const ModelBenchOptions& o, ModelBenchResult& r) {
  const double seconds = timed_steps(sys, o, o.settle_steps);
  report(sys, o, seconds, sys.particles().size(), r);
}

}  // namespace

ModelBenchResult run_model_bench(const ModelBenchOptions& o) {
  if (o.n == 0) throw Error("bench model: --n must be at least 1");
  if (o.threads > 0) set_thread_count(o.threads);
  ModelBenchResult r;
  r.kind = o.kind;
  r.threads = thread_count();
  if (o.device != "cpu" && o.device != "gpu") throw Error("bench model: --device must be cpu or gpu");
  if (o.device == "gpu" && o.kind != "spring-mass" && o.kind != "fire" && !(o.kind == "sph" && o.solver == "wcsph"))
    throw Error("bench model: --device gpu steps --kind spring-mass, sph (--solver wcsph) and fire only so far (docs/gpu.md)");
  if (o.kind == "spring-mass") {
    // The sample: 64³ cells of 2 r over a 2-unit world, particles on a jittered lattice of
    // spacing 2 r falling under gravity and splashing against the walls.
    models::SpringMassSettings s;
    s.radius = 1.0 / 64;
    s.density = 1000;
    s.spring = 2000;
    s.damping = 0.02;
    s.shear = 0.1;
    s.gravity = {0, 0, -9.81};
    s.domain.box = {{0, 0, 0}, {2, 2, 2}};
    s.walls = box_walls(s.domain.box, -1, "box");
    const double m = s.density * 4.0 / 3.0 * 3.14159265358979 * std::pow(s.radius, 3);
    s.dt = 0.1 * std::sqrt(0.5 * m / s.spring);
    ParticleSet p;
    cube(p, o.n, {0.5, 0.5, 0.2}, 2 * s.radius * 1.001, 0.01, 1);
    if (p.size() > 0 && (p.z.back() > 2.0 - s.radius)) throw Error("bench model: --n is too large for the 2 m box");
    models::SpringMassSystem sys(s, std::move(p));
    if (o.device == "gpu") sys.set_step_backend(gpu::make_spring_mass_backend());
    r.device = sys.step_backend() ? sys.step_backend()->name() : "cpu";
    const std::uint64_t before = sys.rebuilds();
    time_steps(sys, o, r);
    r.contacts = sys.stats().contacts;
    r.rebuilds = sys.rebuilds() - before;
  } else if (o.kind == "sph") {
    models::SphSettings s;
    s.spacing = 0.01;
    s.gravity = {0, 0, -9.81};
    const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(double(o.n)) - 1e-9));
    const double L = s.spacing * double(side);
    // The tank's walls, and the domain one kernel width beyond them: a particle may come up to
    // the first wall layer (half a spacing behind the wall) without leaving the domain.
    const Box tank{{0, 0, 0}, {3 * L, L, 2 * L}};
    s.walls = box_walls(tank, -1, "box");
    const double margin = 3 * s.spacing;
    s.domain.box = {{-margin, -margin, -margin}, {3 * L + margin, L + margin, 2 * L + margin}};
    ParticleSet p;
    cube(p, o.n, {0, 0, 0}, s.spacing, 0.0, 1);
    if (o.solver != "wcsph" && o.solver != "iisph") throw Error("bench model: --solver must be wcsph or iisph");
    if (!(o.dt_factor > 0 && o.dt_factor <= models::SphSystem::kMaxCourant))
      throw Error("bench model: --dt-factor must be in (0, 0.4]");
    s.dt = 1;
    s.allow_large_dt = true;
    r.wcsph_dt = 0.25 * models::SphSystem(s, p).critical_time_step();  // the weakly compressible default
    if (o.solver == "iisph") s.solver = models::SphSettings::Solver::kIisph;
    s.dt = o.dt_factor * models::SphSystem(s, p).critical_time_step();
    s.allow_large_dt = false;
    models::SphSystem sys(s, std::move(p));
    double seconds = 0, iterations = 0;
    if (o.device == "gpu") {
      // All steps in one call on the backend (the particles stay there): the compression
      // figures are then the last step's.
      sys.set_step_backend(gpu::make_sph_backend());
      seconds = timed_steps(sys, o, o.settle_steps);
      r.peak_compression = sys.stats().max_compression, r.mean_compression = sys.stats().mean_compression;
    }
    r.device = sys.step_backend() ? sys.step_backend()->name() : "cpu";
    for (std::uint64_t k = 0; k < o.settle_steps && o.device != "gpu"; ++k) sys.step();
    // Timed steps with the per-step density check outside the clock (it is a diagnostic).
    for (std::uint64_t k = 0; k < o.steps && o.device != "gpu"; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      sys.step();
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      iterations += sys.last_iterations();
      const models::SphStats st = sys.stats();
      r.peak_compression = std::max(r.peak_compression, st.max_compression);
      r.mean_compression += st.mean_compression / double(o.steps);
    }
    report(sys, o, seconds, sys.particles().size(), r);
    const models::SphStats st = sys.stats();
    r.max_density_error = st.max_density_error;
    r.mean_density_error = st.mean_density_error;
    r.solver = o.solver;
    r.dt_ratio = r.dt / r.wcsph_dt;
    r.mean_iterations = iterations / double(o.steps);
  } else if (o.kind == "vortex") {
    // A thick ring: radius 1 m, vortons spread uniformly through a core of 0.2 m, Γ = 1 m²/s.
    models::VortexSettings s;
    if (o.sum == "grid-far-field") s.sum = models::VortexSum::kGridFarField;
    else if (o.sum == "grid") s.sum = models::VortexSum::kGrid;
    else if (o.sum == "direct") s.sum = models::VortexSum::kDirect;
    else throw Error("bench model: --sum must be grid-far-field, grid or direct");
    const double core = 0.2, volume = 2 * 3.14159265358979 * 3.14159265358979 * core * core / double(o.n);
    s.core = 1.5 * std::cbrt(volume);
    s.volume = volume;
    s.domain.box = {{-5, -5, -5}, {5, 5, 5}};
    models::Vortons v;
    Random rng(1);
    while (v.size() < o.n) {
      const double t = 2 * 3.14159265358979 * rng.uniform(), a = rng.uniform(-core, core), b = rng.uniform(-core, core);
      if (a * a + b * b > core * core) continue;
      const double R = 1 + a;
      const double strength = volume / (3.14159265358979 * core * core);  // ω V with ω = Γ / (π core²)
      v.add(static_cast<std::uint32_t>(v.size()), {R * std::cos(t), R * std::sin(t), b},
            {-strength * std::sin(t), strength * std::cos(t), 0}, 300);
    }
    s.dt = 1;
    s.allow_large_dt = true;
    s.dt = 0.25 * models::VortexSystem(s, v).critical_time_step();
    s.allow_large_dt = false;
    models::VortexSystem sys(s, std::move(v));
    r.sum = o.sum;
    report(sys, o, timed_steps(sys, o, o.settle_steps), o.n, r);
  } else if (o.kind == "fire") {
    models::FireSettings s;
    s.dt = 5e-3;
    s.gravity = {0, 0, -9.81};
    s.cooling = 1.5;
    s.drag_time = 0.05;
    s.wind = {0.3, 0, 0};
    s.turbulence = 0.4;
    s.turbulence_scale = 0.15;
    s.domain.box = {{-10, -10, -1}, {10, 10, 50}};
    models::Emitter e;
    e.kind = models::EmitterKind::kDisc;
    e.position = {0, 0, 0.02};
    e.radius = 0.15;
    e.lifetime = 1.5;
    e.rate = double(o.n) / e.lifetime;
    e.temperature = 1500;
    e.velocity = {0, 0, 0.3};
    e.velocity_spread = 0.2;
    e.label = "bench emitter";
    s.emitters.push_back(e);
    models::FireSystem sys(s);
    if (o.device == "gpu") sys.set_step_backend(gpu::make_fire_backend());
    r.device = sys.step_backend() ? sys.step_backend()->name() : "cpu";
    // Settle until the population is steady (one lifetime), then time.
    const auto settle = std::max<std::uint64_t>(o.settle_steps, static_cast<std::uint64_t>(e.lifetime / s.dt) + 1);
    const double seconds = timed_steps(sys, o, settle);
    report(sys, o, seconds, sys.particles().size(), r);
  } else {
    throw Error("bench model: --kind must be spring-mass, sph, vortex or fire");
  }
  return r;
}

std::string to_json(const ModelBenchResult& r) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "{\"kind\": \"%s\", \"n\": %zu, \"steps\": %llu, \"threads\": %d, \"dt\": %.6g, \"seconds\": %.6g, "
                "\"particle_steps_per_s\": %.6g, \"steps_per_s\": %.6g, \"contacts\": %zu, \"rebuilds\": %llu, "
                "\"bytes_per_particle\": %.1f, \"max_density_error\": %.6g, \"mean_density_error\": %.6g, \"sum\": \"%s\", "
                "\"solver\": \"%s\", \"peak_compression\": %.6g, \"mean_compression\": %.6g, \"wcsph_dt\": %.6g, \"dt_ratio\": %.6g, "
                "\"mean_iterations\": %.4g, \"device\": \"%s\"}",
                r.kind.c_str(), r.n, static_cast<unsigned long long>(r.steps), r.threads, r.dt, r.seconds,
                r.particle_steps_per_s, r.steps_per_s, r.contacts, static_cast<unsigned long long>(r.rebuilds),
                r.bytes_per_particle, r.max_density_error, r.mean_density_error, r.sum.c_str(),
                r.solver.c_str(), r.peak_compression, r.mean_compression, r.wcsph_dt, r.dt_ratio, r.mean_iterations,
                r.device.c_str());
  return buf;
}

std::string to_text(const ModelBenchResult& r) {
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "model benchmark: %s, %zu particles, %llu steps of %.3g s, %d thread(s)\n"
                "%.4f s, %.4g steps/s, %.4g particle-steps/s, %.1f bytes per particle\n",
                r.kind.c_str(), r.n, static_cast<unsigned long long>(r.steps), r.dt, r.threads, r.seconds,
                r.steps_per_s, r.particle_steps_per_s, r.bytes_per_particle);
  std::string text = buf;
  if (r.kind == "sph") {
    std::snprintf(buf, sizeof buf,
                  "solver %s: dt %.4g s = %.3g x the weakly compressible %.4g s, %.3g Jacobi iterations/step\n"
                  "compression max(rho/rho0 - 1, 0) over the timed steps: peak %.4g, mean %.4g\n"
                  "|rho/rho0 - 1| at the end (with the free surface's kernel deficit): max %.4g, mean %.4g\n",
                  r.solver.c_str(), r.dt, r.dt_ratio, r.wcsph_dt, r.mean_iterations, r.peak_compression,
                  r.mean_compression, r.max_density_error, r.mean_density_error);
    text += buf;
  }
  return text;
}

}  // namespace cascade::bench
