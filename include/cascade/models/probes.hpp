#pragma once
/// \file Probes: reductions over the particles (optionally inside a box) written as columns of
/// stats.csv at every output step — the surge front of a dam break (max x), the centre of a
/// vortex ring (centroid), how many particles are in a region, their energy. The same probes
/// serve every model and DEM. See docs/scene-format.md ([[probes]]).

#include <optional>
#include <string>
#include <vector>

#include "cascade/models/particle_set.hpp"

namespace cascade::models {

enum class ProbeKind { kMax, kMin, kCentroid, kCount, kEnergy };

struct Probe {
  std::string name;
  ProbeKind kind = ProbeKind::kCount;
  int axis = -1;              ///< 0, 1, 2 for max and min
  std::optional<Box> region;  ///< only particles inside [min, max] count; absent: all
};

/// The particles a probe reduces over. Particles with infinite mass (inv_mass 0: fixed mesh
/// walls) are left out.
struct ProbeInput {
  std::size_t n = 0;
  const double *x = nullptr, *y = nullptr, *z = nullptr, *vx = nullptr, *vy = nullptr, *vz = nullptr;
  const double* inv_mass = nullptr;  ///< per particle; null: every particle has `mass`
  double mass = 0;
  Vec3 gravity{0, 0, 0};
};

/// stats.csv columns of the probes, in order: `name`, or name_x, name_y, name_z for a centroid.
[[nodiscard]] std::vector<std::string> probe_columns(const std::vector<Probe>& probes);

/// The probes' values in column order, appended to `out`. Over an empty region max, min and
/// centroid are NaN, count and energy 0. Energy: translational kinetic plus gravitational
/// potential energy (m g·x measured from the origin).
void evaluate_probes(const std::vector<Probe>& probes, const ProbeInput& in, std::vector<double>& out);

}  // namespace cascade::models
