#include "cascade/models/probes.hpp"

#include <algorithm>
#include <limits>

namespace cascade::models {

std::vector<std::string> probe_columns(const std::vector<Probe>& probes) {
  std::vector<std::string> cols;
  for (const Probe& p : probes) {
    if (p.kind == ProbeKind::kCentroid) {
      for (const char* s : {"_x", "_y", "_z"}) cols.push_back(p.name + s);
    } else {
      cols.push_back(p.name);
    }
  }
  return cols;
}

void evaluate_probes(const std::vector<Probe>& probes, const ProbeInput& in, std::vector<double>& out) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double* pos[3] = {in.x, in.y, in.z};
  for (const Probe& p : probes) {
    double best = p.kind == ProbeKind::kMax ? -std::numeric_limits<double>::infinity()
                                            : std::numeric_limits<double>::infinity();
    double sum[3] = {0, 0, 0}, energy = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < in.n; ++i) {
      if (in.inv_mass && in.inv_mass[i] == 0) continue;
      if (p.region) {
        bool inside = true;
        for (int a = 0; a < 3; ++a) inside = inside && pos[a][i] >= p.region->min[a] && pos[a][i] <= p.region->max[a];
        if (!inside) continue;
      }
      ++count;
      switch (p.kind) {
        case ProbeKind::kMax: best = std::max(best, pos[p.axis][i]); break;
        case ProbeKind::kMin: best = std::min(best, pos[p.axis][i]); break;
        case ProbeKind::kCentroid:
          for (int a = 0; a < 3; ++a) sum[a] += pos[a][i];
          break;
        case ProbeKind::kCount: break;
        case ProbeKind::kEnergy: {
          const double m = in.inv_mass ? 1.0 / in.inv_mass[i] : in.mass;
          const double v2 = in.vx[i] * in.vx[i] + in.vy[i] * in.vy[i] + in.vz[i] * in.vz[i];
          energy += 0.5 * m * v2 - m * (in.gravity[0] * in.x[i] + in.gravity[1] * in.y[i] + in.gravity[2] * in.z[i]);
          break;
        }
      }
    }
    switch (p.kind) {
      case ProbeKind::kMax:
      case ProbeKind::kMin: out.push_back(count > 0 ? best : nan); break;
      case ProbeKind::kCentroid:
        for (int a = 0; a < 3; ++a) out.push_back(count > 0 ? sum[a] / double(count) : nan);
        break;
      case ProbeKind::kCount: out.push_back(double(count)); break;
      case ProbeKind::kEnergy: out.push_back(energy); break;
    }
  }
}

}  // namespace cascade::models
