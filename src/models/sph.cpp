#include "cascade/models/sph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/grid/cell_size.hpp"

namespace cascade::models {

WendlandC2::WendlandC2(double support) : h(support), sigma(21.0 / (2.0 * std::numbers::pi * support * support * support)) {}

namespace {

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Σ W over an infinite cubic lattice of spacing dx around one of its points (self included):
// the particle mass ρ0 / Σ then gives exactly ρ0 in a full lattice, so water at rest starts
// at rest instead of with the kernel's discretisation error as pressure.
double lattice_sum(const WendlandC2& k, double dx) {
  const int reach = static_cast<int>(std::ceil(k.h / dx));
  double sum = 0;
  for (int a = -reach; a <= reach; ++a)
    for (int b = -reach; b <= reach; ++b)
      for (int c = -reach; c <= reach; ++c) sum += k.w(dx * std::sqrt(double(a * a + b * b + c * c)));
  return sum;
}

}  // namespace

SphSystem::SphSystem(SphSettings settings, ParticleSet fluid) : s_(std::move(settings)), p_(std::move(fluid)), kernel_(1.0) {
  if (!(s_.dt > 0)) throw Error("[simulation] dt must be positive");
  if (!(s_.spacing > 0)) throw Error("[model] spacing must be positive");
  if (!(s_.rest_density > 0)) throw Error("[model] rest_density must be positive");
  if (!(s_.viscosity >= 0)) throw Error("[model] viscosity must be >= 0");
  if (!(s_.gravity_ramp >= 0)) throw Error("[model] gravity_ramp must be >= 0");
  if (p_.size() == 0) throw Error("no fluid particles: add [[fluid]] blocks");
  const double width = s_.kernel_width > 0 ? s_.kernel_width : 3.0 * s_.spacing;
  if (width < 1.5 * s_.spacing)
    throw Error("[model] kernel_width " + std::to_string(width) + " is below 1.5 spacing: too few neighbours");
  kernel_ = WendlandC2(cell_size::sph(width));
  for (int a = 0; a < 3; ++a)
    if (s_.domain.periodic[a] && s_.domain.box.max[a] - s_.domain.box.min[a] < 2.0 * width)
      throw Error("[domain] a periodic axis must be at least twice the kernel width long");
  mass_ = s_.rest_density / lattice_sum(kernel_, s_.spacing);
  const double g = std::sqrt(dot(s_.gravity, s_.gravity));
  if (s_.sound_speed > 0) {
    c_ = s_.sound_speed;
  } else {
    if (g == 0) throw Error("[model] without gravity, give sound_speed (10 times the fastest expected flow)");
    // Fluid height along gravity: the fastest free-fall speed sqrt(2 g H); c = 10 times it keeps
    // density variations near 1 % (Monaghan 1994).
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const double h = -(s_.gravity[0] * p_.x[i] + s_.gravity[1] * p_.y[i] + s_.gravity[2] * p_.z[i]) / g;
      lo = std::min(lo, h), hi = std::max(hi, h);
    }
    c_ = 10.0 * std::sqrt(2.0 * g * (hi - lo + s_.spacing));
  }
  eos_b_ = s_.rest_density * c_ * c_ / 7.0;
  const double ratio = s_.dt / critical_time_step();
  if (ratio > kMaxCourant && !s_.allow_large_dt)
    throw Error("dt = " + std::to_string(s_.dt) + " s is " + std::to_string(ratio) +
                " of h/c = " + std::to_string(critical_time_step()) + " s (sound speed " + std::to_string(c_) +
                " m/s); the limit is " + std::to_string(kMaxCourant) + " (dt <= " +
                std::to_string(kMaxCourant * critical_time_step()) + " s), or set force_dt = true");
  for (Plane& w : s_.walls) {
    const double len = std::sqrt(dot(w.normal, w.normal));
    if (!(len > 0)) throw Error(w.label + ": the normal must not be zero");
    for (double& c : w.normal) c /= len;
  }
  const Box& box = s_.domain.box;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const Vec3 x{p_.x[i], p_.y[i], p_.z[i]};
    for (int a = 0; a < 3; ++a)
      if (!(x[a] >= box.min[a] && x[a] <= box.max[a]))
        throw Error("fluid particle " + std::to_string(p_.id[i]) + " lies outside the domain");
    for (const Plane& w : s_.walls)
      if (dot({x[0] - w.point[0], x[1] - w.point[1], x[2] - w.point[2]}, w.normal) < 0)
        throw Error("fluid particle " + std::to_string(p_.id[i]) + " starts behind " + w.label);
  }
  sample_walls();
  evaluate();
}

void SphSystem::sample_walls() {
  // Lattice points of the fluid's lattice (domain.min + (k + ½) dx) up to one kernel width
  // behind a wall: a full layer, so every fluid particle near a wall sees a complete kernel.
  const double dx = s_.spacing, h = kernel_.h;
  const Box& box = s_.domain.box;
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = s_.domain.periodic[a] ? box.min[a] : box.min[a] - h;
    hi[a] = s_.domain.periodic[a] ? box.max[a] : box.max[a] + h;
  }
  long first[3], last[3];
  for (int a = 0; a < 3; ++a) {
    first[a] = static_cast<long>(std::ceil((lo[a] - box.min[a]) / dx - 0.5));
    last[a] = static_cast<long>(std::floor((hi[a] - box.min[a]) / dx - 0.5 - 1e-9));
  }
  if (s_.walls.empty()) return;
  const double count = double(last[0] - first[0] + 1) * double(last[1] - first[1] + 1) * double(last[2] - first[2] + 1);
  if (count > 4e9) throw Error("[model] spacing is too small for the domain: more than 4e9 lattice points");
  std::uint32_t id = 0;
  for (long k = first[2]; k <= last[2]; ++k)
    for (long j = first[1]; j <= last[1]; ++j)
      for (long i = first[0]; i <= last[0]; ++i) {
        const Vec3 x{box.min[0] + (double(i) + 0.5) * dx, box.min[1] + (double(j) + 0.5) * dx,
                     box.min[2] + (double(k) + 0.5) * dx};
        double deepest = 1e300;
        for (const Plane& w : s_.walls)
          deepest = std::min(deepest, dot({x[0] - w.point[0], x[1] - w.point[1], x[2] - w.point[2]}, w.normal));
        if (deepest < 0 && deepest >= -h) b_.add(id++, x, {0, 0, 0});
      }
  GridSpec spec;
  spec.cell_size = h;
  spec.periodic = s_.domain.periodic;
  Box bounds;
  for (int a = 0; a < 3; ++a) bounds.min[a] = lo[a], bounds.max[a] = hi[a];
  spec.domain = bounds;
  // The boundary is kept in grid order: the grid reports slots.
  GridSorter sorter;
  sorter.sort(b_, boundary_grid_, spec);
  b_pressure_.assign(b_.size(), 0.0);
  b_rho_.assign(b_.size(), s_.rest_density);
}

Vec3 SphSystem::gravity_now() const {
  if (!(time_ < s_.gravity_ramp)) return s_.gravity;
  const double f = 0.5 * (std::sin((time_ / s_.gravity_ramp - 0.5) * std::numbers::pi) + 1.0);
  return {f * s_.gravity[0], f * s_.gravity[1], f * s_.gravity[2]};
}

void SphSystem::evaluate() {
  const double h = kernel_.h;
  sorter_.sort(p_, grid_, model_grid_spec(h, s_.domain));
  const std::size_t n = p_.size();
  rho_.resize(n), pressure_.resize(n), p_over_rho2_.resize(n);
  const WendlandC2 k = kernel_;
  const double m = mass_, rho0 = s_.rest_density, B = eos_b_;
  const double w0 = k.w(0);
  const bool walls = b_.size() > 0;
  // Densities: Σ m W over fluid (self included) and boundary particles.
  double* rho = rho_.data();
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      double sum = w0;
      if (walls)
        boundary_grid_.for_each_near(p_.x[i], p_.y[i], p_.z[i], h, [&](const PairGeometry& g) { sum += k.w(std::sqrt(g.r2)); });
      rho[i] = sum;
    }
  }, 1024);
  // The fluid neighbours, vectorised over each batch (W without its constant factor; every
  // hit is within the support, so no test on q).
  const double inv_h = 1.0 / h;
  grid_.for_each_neighbor_batch(h, [&](int, const NeighborBatch& b) {
    double sum = 0;
#pragma omp simd reduction(+ : sum)
    for (std::uint32_t q = 0; q < b.count; ++q) {
      const double u = std::sqrt(b.r2[q]) * inv_h, t = 1.0 - u;
      sum += t * t * t * t * (1.0 + 4.0 * u);
    }
    rho[b.i] += k.sigma * sum;
  });
  // Tait equation of state; negative pressures (free surface, kernel truncation) are cut to 0
  // against the tensile instability.
  double* p = pressure_.data();
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      rho[i] *= m;
      const double r = rho[i] / rho0, r2 = r * r, r3 = r2 * r;
      p[i] = std::max(0.0, B * (r3 * r3 * r - 1.0));
    }
  }, 4096);
  // Boundary pressures (Adami et al. 2012, eq. 27, walls at rest): the fluid's pressure
  // Shepard-interpolated to the boundary particle plus the hydrostatic head between them.
  const Vec3 gv = gravity_now();
  parallel_for(b_.size(), [&](std::size_t b, std::size_t e, int) {
    for (std::size_t q = b; q < e; ++q) {
      double sw = 0, sp = 0, sg = 0;
      grid_.for_each_near(b_.x[q], b_.y[q], b_.z[q], h, [&](const PairGeometry& g) {
        const double w = k.w(std::sqrt(g.r2));
        sw += w;
        sp += p[g.j] * w;
        sg -= rho[g.j] * (gv[0] * g.dx + gv[1] * g.dy + gv[2] * g.dz) * w;  // g · (x_b - x_f)
      });
      const double pb = sw > 0 ? std::max(0.0, (sp + sg) / sw) : 0.0;
      b_pressure_[q] = pb;
      b_rho_[q] = rho0 * std::pow(pb / B + 1.0, 1.0 / 7.0);
    }
  }, 256);
  // Accelerations: symmetric pressure gradient and artificial viscosity (Monaghan 1992).
  const double alpha_c = s_.viscosity * c_, hs = 0.5 * h, eta2 = 0.01 * hs * hs;
  const double* vx = p_.vx.data(), *vy = p_.vy.data(), *vz = p_.vz.data();
  double* ax = p_.ax.data(), *ay = p_.ay.data(), *az = p_.az.data();
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      double a[3] = {gv[0], gv[1], gv[2]};
      if (walls) {
        const double pi_rho2 = p[i] / (rho[i] * rho[i]);
        boundary_grid_.for_each_near(p_.x[i], p_.y[i], p_.z[i], h, [&](const PairGeometry& g) {
          const double r = std::sqrt(g.r2);
          const double vr = -(vx[i] * g.dx + vy[i] * g.dy + vz[i] * g.dz);  // v_ib · r_ib, wall at rest
          double coef = pi_rho2 + b_pressure_[g.j] / (b_rho_[g.j] * b_rho_[g.j]);
          if (vr < 0) coef += alpha_c * hs * -vr / ((g.r2 + eta2) * 0.5 * (rho[i] + b_rho_[g.j]));
          const double f = m * coef * k.dw_over_r(r);
          a[0] += f * g.dx, a[1] += f * g.dy, a[2] += f * g.dz;
        });
      }
      ax[i] = a[0], ay[i] = a[1], az[i] = a[2];
    }
  }, 1024);
  // p/ρ² per particle, then the fluid pairs vectorised over each batch: pressure and (for
  // approaching pairs, branch-free) viscosity; dW/dr / r = -20 σ (1 - q)³ / h².
  double* p_rho2 = p_over_rho2_.data();
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) p_rho2[i] = p[i] / (rho[i] * rho[i]);
  }, 4096);
  const double grad = -20.0 * k.sigma / (h * h);
  grid_.for_each_neighbor_batch(h, [&](int, const NeighborBatch& b) {
    const std::uint32_t i = b.i;
    const double vxi = vx[i], vyi = vy[i], vzi = vz[i], pi = p_rho2[i], rhoi = rho[i];
    double sx = 0, sy = 0, sz = 0;
#pragma omp simd reduction(+ : sx, sy, sz)
    for (std::uint32_t q = 0; q < b.count; ++q) {
      const std::uint32_t j = b.j[q];
      const double dx = b.dx[q], dy = b.dy[q], dz = b.dz[q], r2 = b.r2[q];
      const double t = 1.0 - std::sqrt(r2) * inv_h;
      const double vr = (vx[j] - vxi) * dx + (vy[j] - vyi) * dy + (vz[j] - vzi) * dz;  // v_ij · r_ij
      const double visc = alpha_c * hs * std::max(-vr, 0.0) / ((r2 + eta2) * 0.5 * (rhoi + rho[j]));
      const double f = (pi + p_rho2[j] + visc) * (t * t * t);
      sx += f * dx, sy += f * dy, sz += f * dz;
    }
    const double scale = m * grad;
    ax[i] += scale * sx, ay[i] += scale * sy, az[i] += scale * sz;
  });
}

void SphSystem::step() {
  kick_drift(p_, s_.dt, s_.domain, step_ + 1);
  ++step_;
  time_ += s_.dt;
  evaluate();
}

void SphSystem::restore(State st) {
  if (st.particles.size() != p_.size())
    throw Error("the checkpoint holds " + std::to_string(st.particles.size()) + " particles, the scene " +
                std::to_string(p_.size()));
  p_ = std::move(st.particles);
  step_ = st.step;
  time_ = st.time;
  evaluate();
}

SphStats SphSystem::stats() const {
  SphStats st;
  st.energy = energies(p_, mass_, s_.gravity);
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double err = std::abs(rho_[i] / s_.rest_density - 1.0);
    st.max_density_error = std::max(st.max_density_error, err);
    st.mean_density_error += err;
    st.max_speed = std::max(st.max_speed, std::sqrt(p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]));
  }
  st.mean_density_error /= double(p_.size());
  return st;
}

double SphSystem::pressure_at(const Vec3& x) const {
  double sw = 0, sp = 0;
  grid_.for_each_near(x[0], x[1], x[2], kernel_.h, [&](const PairGeometry& g) {
    const double w = kernel_.w(std::sqrt(g.r2));
    sw += w;
    sp += w * pressure_[g.j];
  });
  return sw > 0 ? sp / sw : std::numeric_limits<double>::quiet_NaN();
}

std::size_t SphSystem::memory_bytes() const {
  return p_.memory_bytes() + b_.memory_bytes() + grid_.memory_bytes() + boundary_grid_.memory_bytes() +
         sorter_.memory_bytes() +
         (rho_.capacity() + pressure_.capacity() + b_pressure_.capacity() + b_rho_.capacity()) * sizeof(double);
}

}  // namespace cascade::models
