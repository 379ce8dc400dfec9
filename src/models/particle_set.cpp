#include "cascade/models/particle_set.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"

namespace cascade::models {

void ParticleSet::add(std::uint32_t identity, const Vec3& position, const Vec3& velocity) {
  x.push_back(position[0]), y.push_back(position[1]), z.push_back(position[2]);
  vx.push_back(velocity[0]), vy.push_back(velocity[1]), vz.push_back(velocity[2]);
  ax.push_back(0), ay.push_back(0), az.push_back(0);
  id.push_back(identity);
}

void ParticleSet::check_finite(const char* what) const {
  for (const auto* a : {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az})
    if (!all_finite(*a)) throw Error(std::string(what) + ": a position, velocity or acceleration is not a finite number");
  if (id.size() != size()) throw Error(std::string(what) + ": the ids do not match the particles");
}

std::size_t ParticleSet::memory_bytes() const {
  return (x.capacity() + y.capacity() + z.capacity() + vx.capacity() + vy.capacity() + vz.capacity() +
          ax.capacity() + ay.capacity() + az.capacity()) * sizeof(double) + id.capacity() * sizeof(std::uint32_t);
}

void GridSorter::permute(const UniformGrid& grid, AlignedVector<double>& a) {
  resize_for_overwrite(scratch_, a.size());
  scratch_.resize(a.size());
  grid.gather<double>(a, scratch_);
  a.swap(scratch_);  // both buffers keep their capacity: no allocation from the second step on
}

void GridSorter::sort(ParticleSet& p, UniformGrid& grid, const GridSpec& spec,
                      std::initializer_list<AlignedVector<double>*> extra) {
  grid.build(p.x, p.y, p.z, spec);
  for (AlignedVector<double>* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az}) permute(grid, *a);
  for (AlignedVector<double>* a : extra) permute(grid, *a);
  ids_.resize(p.id.size());
  grid.gather<std::uint32_t>(p.id, ids_);
  p.id.swap(ids_);
}

std::size_t GridSorter::memory_bytes() const {
  return scratch_.capacity() * sizeof(double) + ids_.capacity() * sizeof(std::uint32_t);
}

namespace {
std::string vec_text(double a, double b, double c) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g)", a, b, c);
  return buf;
}
}  // namespace

KickDriftConstants kick_drift_constants(double dt, const ModelDomain& d) {
  KickDriftConstants k;
  k.dt = dt;
  for (int a = 0; a < 3; ++a) {
    // Periodic axes never fail the range test; their coordinates wrap instead.
    k.lo[a] = d.periodic[a] ? -std::numeric_limits<double>::max() : d.box.min[a];
    k.hi[a] = d.periodic[a] ? std::numeric_limits<double>::max() : d.box.max[a];
    k.length[a] = d.box.max[a] - d.box.min[a];
    k.start[a] = d.box.min[a];
    k.periodic[a] = d.periodic[a];
  }
  k.limit2 = d.max_speed * d.max_speed;
  return k;
}

void kick_drift(ParticleSet& p, double dt, const ModelDomain& d, std::uint64_t step) {
  const std::size_t n = p.size();
  const ParticleArrays arrays = particle_arrays(p);
  const KickDriftConstants k = kick_drift_constants(dt, d);
  std::size_t bad = n;
  const int workers = workers_for(n, 4096);
#pragma omp parallel for reduction(min : bad) num_threads(workers) schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    if (kick_drift_particle(i, arrays, k)) bad = std::min(bad, i);
  throw_if_wrong(p, d, step, bad);
}

void throw_if_wrong(const ParticleSet& p, const ModelDomain& d, std::uint64_t step, std::size_t bad) {
  if (bad >= p.size()) return;
  const bool finite = std::isfinite(p.x[bad]) && std::isfinite(p.y[bad]) && std::isfinite(p.z[bad]) &&
                      std::isfinite(p.vx[bad]) && std::isfinite(p.vy[bad]) && std::isfinite(p.vz[bad]);
  const double speed = std::sqrt(p.vx[bad] * p.vx[bad] + p.vy[bad] * p.vy[bad] + p.vz[bad] * p.vz[bad]);
  std::string what;
  if (!finite) what = " is not finite (position " + vec_text(p.x[bad], p.y[bad], p.z[bad]) + ")";
  else if (speed > d.max_speed) what = " blew up: speed " + std::to_string(speed) + " m/s above the limit " + std::to_string(d.max_speed) + " m/s; reduce dt";
  else what = " left the domain at " + vec_text(p.x[bad], p.y[bad], p.z[bad]);
  throw Error("step " + std::to_string(step) + ": particle " + std::to_string(p.id[bad]) + what);
}

Energies energies(const ParticleSet& p, double mass, const Vec3& g) {
  Energies e;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.kinetic += 0.5 * mass * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    e.potential -= mass * (g[0] * p.x[i] + g[1] * p.y[i] + g[2] * p.z[i]);
  }
  return e;
}

GridSpec model_grid_spec(double cell, const ModelDomain& d) {
  GridSpec spec;
  spec.cell_size = cell;
  spec.periodic = d.periodic;
  // A fixed domain keeps the cell layout constant (particles outside would be clamped into the
  // border cells, but kick_drift never lets one leave).
  spec.domain = d.box;
  return spec;
}

void check_solids(std::span<const Solid> solids, const char* where) {
  const auto finite = [](const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); };
  for (std::size_t k = 0; k < solids.size(); ++k) {
    const Solid& b = solids[k];
    if (!finite(b.centre) || !finite(b.velocity) || !finite(b.spin) || !finite(b.acceleration))
      throw Error("sphere " + std::to_string(k) + " " + where + ": its position, velocity, spin or acceleration is not finite");
    if (!(b.radius > 0) || !std::isfinite(b.radius))
      throw Error("sphere " + std::to_string(k) + " " + where + ": the radius must be a positive number");
  }
}

}  // namespace cascade::models
