#include "cascade/io/coarse_grain.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>

#include "cascade/core/atomic_file.hpp"
#include "cascade/core/error.hpp"
#include "output_files.hpp"

namespace cascade {

using namespace io_detail;

namespace {

// Calls f(grid index, weight) for the grid points within 3 w of x. The weights are the
// Gaussian's, cut at 3 w and scaled so that over all the lattice's points in reach (those off
// the grid too) they sum to 1 / cell³: each particle deposits exactly its mass, however the
// grid's points fall around it.
template <class F>
void deposit(const CoarseGrainedFields& g, const Vec3& x, double w, F&& f) {
  const double reach = 3 * w, inv2w2 = 1 / (2 * w * w);
  long lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<long>(std::ceil((x[a] - reach - g.origin[a]) / g.spacing));
    hi[a] = static_cast<long>(std::floor((x[a] + reach - g.origin[a]) / g.spacing));
  }
  auto each = [&](auto&& visit) {
    for (long k = lo[2]; k <= hi[2]; ++k)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long i = lo[0]; i <= hi[0]; ++i) {
          const double dx = g.origin[0] + g.spacing * double(i) - x[0], dy = g.origin[1] + g.spacing * double(j) - x[1],
                       dz = g.origin[2] + g.spacing * double(k) - x[2];
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 <= reach * reach) visit(i, j, k, std::exp(-r2 * inv2w2));
        }
  };
  double sum = 0;
  each([&](long, long, long, double e) { sum += e; });
  if (!(sum > 0)) return;
  const double scale = 1.0 / (sum * g.spacing * g.spacing * g.spacing);
  each([&](long i, long j, long k, double e) {
    if (i < 0 || j < 0 || k < 0 || i >= long(g.dims[0]) || j >= long(g.dims[1]) || k >= long(g.dims[2])) return;
    f(std::size_t(i) + g.dims[0] * (std::size_t(j) + g.dims[1] * std::size_t(k)), e * scale);
  });
}

std::size_t slot_of(const Particles& p, std::uint32_t id) {
  const auto it = std::lower_bound(p.id.begin(), p.id.end(), id);
  return it != p.id.end() && *it == id ? static_cast<std::size_t>(it - p.id.begin()) : p.size();
}

}  // namespace

CoarseGrainedFields coarse_grain(const DemSystem::State& state, const std::vector<ContactRecord>& contacts,
                                 const Box& box, const CoarseGrainSettings& s) {
  if (!(s.cell > 0) || !std::isfinite(s.cell)) throw Error("coarse graining: the cell must be a positive length");
  const double w = s.width > 0 ? s.width : s.cell;
  CoarseGrainedFields g;
  g.origin = box.min, g.spacing = s.cell;
  double points = 1;
  for (int a = 0; a < 3; ++a) {
    const double n = std::floor((box.max[a] - box.min[a]) / s.cell) + 1;
    points *= n;
    g.dims[a] = static_cast<std::size_t>(std::min(n, 1e7));
  }
  if (points > 1e7)
    throw Error("coarse graining: a cell of " + std::to_string(s.cell) + " m puts more than 10^7 points in the domain");
  const std::size_t n = g.dims[0] * g.dims[1] * g.dims[2];
  g.density.assign(n, 0.0), g.velocity.assign(3 * n, 0.0), g.kinetic_stress.assign(9 * n, 0.0),
      g.contact_stress.assign(9 * n, 0.0);
  const Particles& p = state.particles;
  // Density and momentum, then the velocity, then the fluctuations about it.
  for (std::size_t q = 0; q < p.size(); ++q) {
    const double m = 1.0 / p.inv_mass[q];
    deposit(g, {p.x[q], p.y[q], p.z[q]}, w, [&](std::size_t k, double phi) {
      g.density[k] += m * phi;
      g.velocity[3 * k] += m * p.vx[q] * phi, g.velocity[3 * k + 1] += m * p.vy[q] * phi, g.velocity[3 * k + 2] += m * p.vz[q] * phi;
    });
  }
  for (std::size_t k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) g.velocity[3 * k + a] = g.density[k] > 0 ? g.velocity[3 * k + a] / g.density[k] : 0.0;
  for (std::size_t q = 0; q < p.size(); ++q) {
    const double m = 1.0 / p.inv_mass[q];
    deposit(g, {p.x[q], p.y[q], p.z[q]}, w, [&](std::size_t k, double phi) {
      const double v[3] = {p.vx[q] - g.velocity[3 * k], p.vy[q] - g.velocity[3 * k + 1], p.vz[q] - g.velocity[3 * k + 2]};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) g.kinetic_stress[9 * k + static_cast<std::size_t>(3 * a + b)] -= m * v[a] * v[b] * phi;
    });
  }
  for (const ContactRecord& c : contacts) {
    const std::size_t i = slot_of(p, c.id);
    if (i == p.size()) continue;
    Vec3 branch = sub(c.point, {p.x[i], p.y[i], p.z[i]});
    if (c.kind == ContactRecord::Partner::kParticle)
      if (const std::size_t j = slot_of(p, c.partner); j < p.size()) branch = sub({p.x[j], p.y[j], p.z[j]}, {p.x[i], p.y[i], p.z[i]});
    const Vec3 f = add(c.normal_force, c.tangential_force);
    deposit(g, c.point, w, [&](std::size_t k, double phi) {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) g.contact_stress[9 * k + static_cast<std::size_t>(3 * a + b)] += branch[a] * f[b] * phi;
    });
  }
  return g;
}

std::string write_fields_vti(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& g, VtkFormat format) {
  char name[64];
  std::snprintf(name, sizeof name, "fields_%06" PRIu64 ".vti", step);
  AtomicFile file(dir + "/" + name);
  VtkXmlFile x(file.get(), format, "ImageData");
  std::FILE* f = x.file();
  const std::size_t n = g.density.size();
  std::fprintf(f, "  <ImageData WholeExtent=\"0 %zu 0 %zu 0 %zu\" Origin=\"%.17g %.17g %.17g\" Spacing=\"%.17g %.17g %.17g\">\n",
               g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1, g.origin[0], g.origin[1], g.origin[2], g.spacing, g.spacing,
               g.spacing);
  std::fprintf(f, "    <Piece Extent=\"0 %zu 0 %zu 0 %zu\">\n      <PointData Scalars=\"density\" Vectors=\"velocity\">\n",
               g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1);
  x.array(VtkValues::field, "density", 1, n, [&](std::size_t i, int) { return g.density[i]; });
  x.array(VtkValues::field, "velocity", 3, n, [&](std::size_t i, int c) { return g.velocity[3 * i + static_cast<std::size_t>(c)]; });
  x.array(VtkValues::field, "kinetic_stress", 9, n,
          [&](std::size_t i, int c) { return g.kinetic_stress[9 * i + static_cast<std::size_t>(c)]; });
  x.array(VtkValues::field, "contact_stress", 9, n,
          [&](std::size_t i, int c) { return g.contact_stress[9 * i + static_cast<std::size_t>(c)]; });
  x.text("      </PointData>\n    </Piece>\n  </ImageData>\n");
  x.finish();
  file.commit();
  return name;
}

}  // namespace cascade
