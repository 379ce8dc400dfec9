#include "cascade/models/sph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/grid/cell_size.hpp"
#include "cascade/grid/grid_bodies.hpp"
#include "backend_steps.hpp"
#include "sph_detail.hpp"

namespace cascade::models {

WendlandC2::WendlandC2(double support) : h(support), sigma(21.0 / (2.0 * std::numbers::pi * support * support * support)) {}

namespace {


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

SphSystem::SphSystem(SphSettings settings, ParticleSet fluid, std::span<const Solid> solids)
    : s_(std::move(settings)), p_(std::move(fluid)), kernel_(1.0) {
  if (!(s_.dt > 0)) throw Error("[simulation] dt must be positive");
  if (!(s_.spacing > 0)) throw Error("[model] spacing must be positive");
  if (!(s_.rest_density > 0)) throw Error("[model] rest_density must be positive");
  if (!(s_.viscosity >= 0)) throw Error("[model] viscosity must be >= 0");
  if (!(s_.gravity_ramp >= 0)) throw Error("[model] gravity_ramp must be >= 0");
  if (!(s_.relaxation > 0 && s_.relaxation <= 1) || !(s_.density_tolerance > 0) || s_.max_iterations < 1)
    throw Error("[model] relaxation must lie in (0, 1], density_tolerance be positive, max_iterations at least 1");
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
  for (Wall& w : s_.walls) {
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
    for (const Wall& w : s_.walls)
      if (dot({x[0] - w.point[0], x[1] - w.point[1], x[2] - w.point[2]}, w.normal) < 0)
        throw Error("fluid particle " + std::to_string(p_.id[i]) + " starts behind " + w.label);
  }
  skin_ = 0.1 * kernel_.h;
  neighbors_.configure(kernel_.h, skin_, s_.domain);
  sample_walls();
  if (!solids.empty()) {
    if (s_.solver == SphSettings::Solver::kIisph)
      throw Error("[model] solver = \"iisph\" does not take spheres yet: use the weakly compressible solver");
    set_solids(solids);
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (std::size_t k = 0; k < solids_.size(); ++k) {
        const Solid& b = solids_[k];
        const Vec3 d{p_.x[i] - b.centre[0], p_.y[i] - b.centre[1], p_.z[i] - b.centre[2]};
        if (dot(d, d) < b.radius * b.radius)
          throw Error("fluid particle " + std::to_string(p_.id[i]) + " starts inside sphere " + std::to_string(k) +
                      " (the sphere's index in id order): leave the spheres out of the [[fluid]] blocks");
      }
  }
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
        for (const Wall& w : s_.walls)
          deepest = std::min(deepest, dot({x[0] - w.point[0], x[1] - w.point[1], x[2] - w.point[2]}, w.normal));
        if (deepest < 0 && deepest >= -h) b_.add(id++, x, {0, 0, 0});
      }
  GridSpec spec;
  spec.cell_size = h + skin_;  // the fluid-to-boundary lists reach h + skin
  spec.periodic = s_.domain.periodic;
  Box bounds;
  for (int a = 0; a < 3; ++a) bounds.min[a] = lo[a], bounds.max[a] = hi[a];
  spec.domain = bounds;
  // The boundary is kept in grid order: the grid reports slots.
  GridSorter sorter;
  sorter.sort(b_, boundary_grid_, spec);
  // The same cells as first/last (the seed's form, which a step backend's bodies read).
  b_first_.assign(boundary_grid_.cell_count(), gpu::kEmptyCell), b_last_.assign(boundary_grid_.cell_count(), gpu::kEmptyCell);
  for (std::size_t c = 0; c < boundary_grid_.cell_count(); ++c)
    if (boundary_grid_.cell_begin(c) != boundary_grid_.cell_end(c))
      b_first_[c] = boundary_grid_.cell_begin(c), b_last_[c] = boundary_grid_.cell_end(c) - 1;
  b_pressure_.assign(b_.size(), 0.0);
  b_rho_.assign(b_.size(), s_.rest_density);
  b_p_over_rho2_.assign(b_.size(), 0.0);
}

Vec3 SphSystem::gravity_now() const {
  if (!(time_ < s_.gravity_ramp)) return s_.gravity;
  const double f = 0.5 * (std::sin((time_ / s_.gravity_ramp - 0.5) * std::numbers::pi) + 1.0);
  return {f * s_.gravity[0], f * s_.gravity[1], f * s_.gravity[2]};
}

void SphSystem::list_boundary(const double* x, const double* y, const double* z) {
  // Fluid → boundary partners within h + skin (two passes: counts, then entries; slot order),
  // then the transpose, boundary → fluid, for the wall pressures.
  const std::size_t n = p_.size(), nb = b_.size();
  const double reach = kernel_.h + skin_;
  fb_begin_.assign(n + 1, 0);
  if (nb == 0) {
    bf_begin_.assign(1, 0);
    return;
  }
  sph_detail::build_rows(n, fb_begin_, fb_index_, 1024, [&](std::size_t i, auto&& add) {
    boundary_grid_.for_each_near(x[i], y[i], z[i], reach, [&](const PairGeometry& g) { add(g.j); });
  });
  sph_detail::transpose_rows(n, nb, fb_begin_.data(), fb_index_.data(), bf_begin_, bf_index_, cursor_);
}

void SphSystem::step() {
  kick_drift(p_, s_.dt, s_.domain, step_ + 1);
  ++step_;
  time_ += s_.dt;
  evaluate();
}

SphView SphSystem::view() {
  const VerletList& list = neighbors_.list();
  const double* period = neighbors_.period();
  const double h = kernel_.h, hs = 0.5 * h;
  SphView v;
  v.n = static_cast<std::uint32_t>(p_.size());
  v.entries = static_cast<std::uint32_t>(list.entries());
  v.p = particle_arrays(p_);
  v.id = p_.id.data();
  v.row_begin = list.begin(), v.partner = list.index();
  v.x0 = list.reference(0).data(), v.y0 = list.reference(1).data(), v.z0 = list.reference(2).data();
  v.rho = rho_.data(), v.pressure = pressure_.data(), v.p_over_rho2 = p_over_rho2_.data();
  v.nb = static_cast<std::uint32_t>(b_.size());
  v.wall_entries = v.nb > 0 ? fb_begin_[p_.size()] : 0;
  v.bx = b_.x.data(), v.by = b_.y.data(), v.bz = b_.z.data();
  v.b_layout = boundary_grid_.layout();
  v.b_cells = static_cast<std::uint32_t>(b_first_.size());
  v.b_first = b_first_.data(), v.b_last = b_last_.data();
  v.fb_begin = fb_begin_.data(), v.fb_index = fb_index_.data(), v.bf_begin = bf_begin_.data(), v.bf_index = bf_index_.data();
  v.b_pressure = b_pressure_.data(), v.b_rho = b_rho_.data(), v.b_p_over_rho2 = b_p_over_rho2_.data();
  v.law = {h * h, 1.0 / h, s_.viscosity * c_ * hs, 0.01 * hs * hs};
  v.m_sigma = mass_ * kernel_.sigma;
  v.rest_density = s_.rest_density, v.eos_b = eos_b_;
  v.accel_scale = mass_ * -20.0 * kernel_.sigma / (h * h);
  v.wall_reach = h + skin_;
  for (int a = 0; a < 3; ++a) v.period[a] = period[a], v.inv_period[a] = period[a] > 0 ? 1.0 / period[a] : 0.0;
  return v;
}

void SphSystem::set_step_backend(std::shared_ptr<SphBackend> backend) {
  if (backend && s_.solver == SphSettings::Solver::kIisph)
    throw Error("[model] solver = \"iisph\" steps on the CPU only: the GPU backend runs the weakly compressible solver");
  if (backend && !solids_.empty()) throw Error("SPH water with solids (a World) steps on the CPU only");
  backend_ = std::move(backend);
}

void SphSystem::advance(std::uint64_t steps) {
  if (!backend_) {
    for (std::uint64_t s = 0; s < steps; ++s) step();
    return;
  }
  // The forces under the gravity of the step's end; where the backend rebuilt, the host builds
  // the wall lists from the positions it built on (the backend's, the same bits).
  if (!solids_.empty()) throw Error("SPH water with solids (a World) steps on the CPU only");
  SphBackend& device = *backend_;
  detail::advance_on_backend(
      device, {p_, neighbors_, s_.domain, step_, time_, s_.dt, adopted_}, steps, [&] { return view(); },
      [&] { list_boundary(adopted_[0].data(), adopted_[1].data(), adopted_[2].data()); },
      [&] {
        neighbors_.rebuild(p_, {&pressure_});
        list_boundary(p_.x.data(), p_.y.data(), p_.z.data());
      },
      [&] {
        const Vec3 g = gravity_now();
        device.forces(g.data());
      });
}

SphSystem::State SphSystem::state() const { return neighbors_.state(p_, step_, time_); }

void SphSystem::restore(State st) {
  neighbors_.restore(st, p_, step_, time_);
  // The boundary lists of the last build, from the positions it was built on.
  list_boundary(st.x0.data(), st.y0.data(), st.z0.data());
  evaluate();
}

SphStats SphSystem::stats() const {
  SphStats st;
  st.energy = energies(p_, mass_, s_.gravity);
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double err = std::abs(rho_[i] / s_.rest_density - 1.0);
    st.max_density_error = std::max(st.max_density_error, err);
    st.mean_density_error += err;
    const double compression = std::max(0.0, rho_[i] / s_.rest_density - 1.0);
    st.max_compression = std::max(st.max_compression, compression);
    st.mean_compression += compression;
    st.max_speed = std::max(st.max_speed, std::sqrt(p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]));
  }
  st.mean_density_error /= double(p_.size());
  st.mean_compression /= double(p_.size());
  return st;
}

double SphSystem::pressure_at(const Vec3& x) const {
  // Candidates from the grid of the last build (no particle has moved skin / 2 since), then
  // the distance now.
  double sw = 0, sp = 0;
  const double* period = neighbors_.period();
  neighbors_.grid().for_each_in_box(x[0], x[1], x[2], kernel_.h + skin_, [&](const PairGeometry& g) {
    double d[3] = {p_.x[g.j] - x[0], p_.y[g.j] - x[1], p_.z[g.j] - x[2]};
    for (int a = 0; a < 3; ++a)
      if (period[a] > 0) d[a] -= period[a] * std::nearbyint(d[a] / period[a]);
    const double w = kernel_.w(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
    sw += w;
    sp += w * pressure_[g.j];
  });
  return sw > 0 ? sp / sw : std::numeric_limits<double>::quiet_NaN();
}

std::size_t SphSystem::iisph_bytes() const {
  std::size_t doubles = rho_adv_.capacity() + aii_.capacity() + p_next_.capacity() + q_.capacity();
  for (int k = 0; k < 3; ++k) doubles += vadv_[k].capacity() + dii_[k].capacity() + sum_dp_[k].capacity();
  return doubles * sizeof(double);
}

std::size_t SphSystem::memory_bytes() const {
  return p_.memory_bytes() + b_.memory_bytes() + neighbors_.memory_bytes() + boundary_grid_.memory_bytes() +
         (rho_.capacity() + pressure_.capacity() + p_over_rho2_.capacity() + b_pressure_.capacity() + b_rho_.capacity() +
          b_p_over_rho2_.capacity()) * sizeof(double) +
         (fb_begin_.capacity() + fb_index_.capacity() + bf_begin_.capacity() + bf_index_.capacity() + cursor_.capacity()) *
             sizeof(std::uint32_t) +
         iisph_bytes();
}

}  // namespace cascade::models
