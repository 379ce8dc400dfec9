#pragma once
// What the kinds' runs share: the summary lines, the probes' input, resuming into the folder of
// the run that wrote the checkpoint, and the base that hands a run's calls to its TimeLoop.
// Internal to src/run.
#include <algorithm>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/models/particle_set.hpp"
#include "cascade/models/probes.hpp"
#include "cascade/run/simulation.hpp"
#include "time_loop.hpp"

namespace cascade::run_detail {

// `dissipated`: the energy ledger's, when the scene keeps it ([output] energy).
inline void print_energies(double kinetic, double rotational, double potential, double elastic,
                           std::optional<double> dissipated = std::nullopt) {
  std::printf("energy [J]: kinetic %.6g, rotational %.6g, potential %.6g, elastic %.6g, total %.6g", kinetic,
              rotational, potential, elastic, kinetic + rotational + potential + elastic);
  if (dissipated) std::printf("; dissipated since the start %.6g", *dissipated);
  std::printf("\n");
}

inline void print_rate(std::uint64_t steps, double time, const RunResult& r, std::size_t n) {
  std::printf("steps %llu, simulated time %.6g s, wall time %.3f s, %.3g particle-steps/s\n",
              static_cast<unsigned long long>(steps), time, r.wall,
              r.wall > 0 ? double(r.steps_done) * double(n) / r.wall : 0.0);
  std::printf("time in the steps %.4f s, at step boundaries (frames, rows, checkpoints, events, flow) %.4f s\n",
              r.in_steps, std::max(0.0, r.wall - r.in_steps));
}

// The probes' values for the current state (empty without probes).
inline models::ProbeInput probe_input(const Particles& p, const Vec3& g) {
  return {p.size(), p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(), p.inv_mass.data(), 0, g};
}
inline models::ProbeInput probe_input(const RigidBodies& b, const Vec3& g) {
  return {b.size(), b.x.data(), b.y.data(), b.z.data(), b.vx.data(), b.vy.data(), b.vz.data(), b.inv_mass.data(), 0, g};
}
inline models::ProbeInput probe_input(const models::ParticleSet& p, double mass, const Vec3& g) {
  return {p.size(), p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(), nullptr, mass, g};
}
class ProbeValues {
 public:
  explicit ProbeValues(const std::vector<models::Probe>& probes) : probes_(probes) {}
  std::span<const double> operator()(const models::ProbeInput& in) {
    values_.clear();
    models::evaluate_probes(probes_, in, values_);
    return values_;
  }

 private:
  const std::vector<models::Probe>& probes_;
  std::vector<double> values_;
};

// Resuming into the folder of the run that wrote the checkpoint continues its output: the CSV
// rows and the frames of the series after the checkpoint's step are dropped (the resumed run
// writes them again), the rest kept.
inline void continue_outputs(const std::string& dir, std::uint64_t step, std::initializer_list<PvdSeries*> series) {
  trim_outputs_after(dir, step);
  for (PvdSeries* s : series) s->continue_from(step);
}

// A system built from the scene, its errors naming the scene file.
template <class Make>
auto built(const Scene& scene, Make&& make) {
  try {
    return make();
  } catch (const Error& e) {
    throw Error(scene.source + ": " + e.what());
  }
}

// A run whose stepping, checkpoints and Ctrl-C are its TimeLoop's (made by the kind's
// constructor once its system and outputs are there).
template <class System>
class LoopedRun : public Simulation {
 public:
  RunResult run_to(std::uint64_t last) override { return loop_->run_to(last); }
  std::string checkpoint() override { return loop_->save_now(); }
  [[nodiscard]] const std::string& interrupted_at() const override { return loop_->interrupted_at(); }

 protected:
  using Simulation::Simulation;
  [[nodiscard]] bool resuming(const RunOptions& o) const { return !o.resume.empty(); }
  std::optional<TimeLoop<System>> loop_;
};

}  // namespace cascade::run_detail
