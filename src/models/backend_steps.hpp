#pragma once
// Internal to the particle models (spring_mass.cpp, sph.cpp): advance()'s steps on a step
// backend that sorts and lists on its own (SpringMassBackend, SphBackend). step()'s decisions in
// its order, the bodies on the backend: the kick and drift (and the domain check), the list's
// move test, the rebuild (on the backend; on the host where it cannot), the forces. The host
// takes the backend's particles before an error and at the end, and, where it rebuilt, its order
// and the list positions (SortedNeighbors::adopt).

#include <cstdint>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/models/model_bodies.hpp"
#include "cascade/models/particle_set.hpp"
#include "cascade/models/sorted_neighbors.hpp"

namespace cascade::models::detail {

// What the loop keeps of the system: its particles, list, domain, clock, and the arrays the
// backend's list positions come back into.
struct BackendStepper {
  ParticleSet& p;
  SortedNeighbors& neighbors;
  const ModelDomain& domain;
  std::uint64_t& step;
  double& time;
  double dt;
  AlignedVector<double> (&adopted)[3];
};

// view(): the system's view of its arrays; adopted(): after the host took the backend's order
// (its own per-slot tables and lists from the positions in s.adopted); host_rebuild(): the host's
// own rebuild; forces(): the backend's forces pass of this step.
template <class Backend, class View, class Adopted, class HostRebuild, class Forces>
void advance_on_backend(Backend& device, BackendStepper s, std::uint64_t steps, View view, Adopted adopted,
                        HostRebuild host_rebuild, Forces forces) {
  if (steps == 0) return;
  auto v = view();
  device.upload(v);
  const KickDriftConstants k = kick_drift_constants(s.dt, s.domain);
  const double half_skin = 0.5 * s.neighbors.skin(), limit2 = half_skin * half_skin;
  const double reach = s.neighbors.cutoff() + s.neighbors.skin();
  std::uint64_t built_there = 0;  // rebuilds on the backend since the host last took its order
  auto take_back = [&] {
    device.download(v);
    if (built_there == 0) return;
    const std::size_t n = s.p.size();
    for (AlignedVector<double>& a : s.adopted) resize_for_overwrite(a, n);
    device.download_order(s.p.id.data(), s.adopted[0].data(), s.adopted[1].data(), s.adopted[2].data());
    s.neighbors.adopt({s.adopted[0].data(), n}, {s.adopted[1].data(), n}, {s.adopted[2].data(), n}, built_there);
    adopted();
    built_there = 0;
    v = view();
  };
  for (std::uint64_t step = 0; step < steps; ++step) {
    const auto r = device.kick(k);
    if (r.wrong < s.p.size()) take_back(), throw_if_wrong(s.p, s.domain, s.step + 1, r.wrong);
    ++s.step;
    s.time += s.dt;
    if (!(r.max_move2 <= limit2)) {
      if (device.rebuild(s.neighbors.grid().layout(), reach)) {
        ++built_there;
      } else {
        take_back();
        host_rebuild();
        v = view();
        device.upload(v);
      }
    }
    forces();
  }
  take_back();
}

}  // namespace cascade::models::detail
