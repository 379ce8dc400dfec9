#include "cascade/models/sph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/simd.hpp"
#include "cascade/grid/cell_size.hpp"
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
  if (nb == 0) return;
  sph_detail::build_rows(n, fb_begin_, fb_index_, 1024, [&](std::size_t i, auto&& add) {
    boundary_grid_.for_each_near(x[i], y[i], z[i], reach, [&](const PairGeometry& g) { add(g.j); });
  });
  sph_detail::transpose_rows(n, nb, fb_begin_.data(), fb_index_.data(), bf_begin_, bf_index_, cursor_);
}

using sph_detail::kLanes;
using sph_detail::Separation;
using sph_detail::Vec;

namespace {
enum class Partner { kFluid, kWall, kSolid };
}  // namespace

void SphSystem::boundary_pressures(const double* p, const Vec3& gv) {
  const Separation sep{neighbors_.period(), neighbors_.period()[0] > 0 || neighbors_.period()[1] > 0 ||
                                                neighbors_.period()[2] > 0};
  const sph_detail::FluidAt fluid{p_.x.data(), p_.y.data(), p_.z.data(), rho_.data(), p, kernel_.h, s_.rest_density,
                                  eos_b_, s_.solver == SphSettings::Solver::kIisph, sep};
  sph_detail::BoundaryPressures walls{b_.x.data(), b_.y.data(), b_.z.data(), nullptr, nullptr, nullptr,
                                      bf_begin_.data(), bf_index_.data(), b_pressure_.data(), b_rho_.data(),
                                      b_p_over_rho2_.data(), b_.size()};
  sph_detail::extrapolate_pressures(fluid, walls, gv);
}

void SphSystem::evaluate() {
  pressure_.resize(p_.size());  // IISPH starts from the last pressures: sorted with the particles
  if (neighbors_.update(p_, {&pressure_})) list_boundary(p_.x.data(), p_.y.data(), p_.z.data());
  if (!solids_.empty()) list_solids();
  const double h = kernel_.h, h2 = h * h, inv_h = 1.0 / h;
  const std::size_t n = p_.size();
  rho_.resize(n), pressure_.resize(n), p_over_rho2_.resize(n);
  const double m = mass_, rho0 = s_.rest_density, B = eos_b_, sigma = kernel_.sigma;
  const bool incompressible = s_.solver == SphSettings::Solver::kIisph;
  const double* x = p_.x.data(), *y = p_.y.data(), *z = p_.z.data();
  const double* bx = b_.x.data(), *by = b_.y.data(), *bz = b_.z.data();
  const std::uint32_t* begin = neighbors_.list().begin();
  const std::uint32_t* index = neighbors_.list().index();
  const Separation sep{neighbors_.period(), neighbors_.period()[0] > 0 || neighbors_.period()[1] > 0 ||
                                                neighbors_.period()[2] > 0};
  // W / σ over a list run for the lanes in m within the support.
  auto kernel_sum = [&](const double* xs, const double* ys, const double* zs, const std::uint32_t* j, std::uint32_t count,
                        Vec xi, Vec yi, Vec zi) {
    Vec sum(0.0);
    for (std::uint32_t q = 0; q < count; q += kLanes) {
      auto mask = simd::first_lanes<Vec>(count - q);
      const Vec dx = sep(xs, j + q, mask, xi, 0), dy = sep(ys, j + q, mask, yi, 1), dz = sep(zs, j + q, mask, zi, 2);
      const Vec r2 = dx * dx + dy * dy + dz * dz;
      mask = mask & (r2 < Vec(h2));
      const Vec u = simd::vsqrt(r2) * Vec(inv_h), t = Vec(1.0) - u, t2 = t * t;
      sum = sum + simd::select(mask, t2 * t2 * (Vec(1.0) + Vec(4.0) * u), Vec(0.0));
    }
    return simd::reduce_add(sum);
  };
  // Densities: Σ m W over fluid partners, the particle itself and the boundary particles.
  double* rho = rho_.data();
  double* p = pressure_.data();
  double* p_rho2 = p_over_rho2_.data();
  // (With and without solids as two instances: the test per particle cost 1.5 % measured.)
  const auto densities = [&](auto with_solids) {
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        const Vec xi(x[i]), yi(y[i]), zi(z[i]);
        double sum = 1.0 + kernel_sum(x, y, z, index + begin[i], begin[i + 1] - begin[i], xi, yi, zi);
        sum += kernel_sum(bx, by, bz, fb_index_.data() + fb_begin_[i], fb_begin_[i + 1] - fb_begin_[i], xi, yi, zi);
        if constexpr (with_solids)
          sum += kernel_sum(sb_.x.data(), sb_.y.data(), sb_.z.data(), fs_index_.data() + fs_begin_[i],
                            fs_begin_[i + 1] - fs_begin_[i], xi, yi, zi);
        rho[i] = m * sigma * sum;
        if (incompressible) continue;
        // Tait equation of state; negative pressures (free surface, kernel truncation) are cut to
        // 0 against the tensile instability.
        const double r = rho[i] / rho0, r2 = r * r, r3 = r2 * r;
        p[i] = std::max(0.0, B * (r3 * r3 * r - 1.0));
        p_rho2[i] = p[i] / (rho[i] * rho[i]);
      }
    }, 512);
  };
  solids_.empty() ? densities(std::false_type{}) : densities(std::true_type{});
  if (incompressible) {
    solve_incompressible();
    return;
  }
  const Vec3 gv = gravity_now();
  boundary_pressures(p, gv);
  if (!solids_.empty()) solid_pressures(p, gv);
  // Accelerations: symmetric pressure gradient and artificial viscosity (Monaghan 1992) for
  // approaching pairs, branch-free; dW/dr / r = -20 σ (1 - q)³ / h². Walls: velocity 0.
  const double alpha_c = s_.viscosity * c_, hs = 0.5 * h, eta2 = 0.01 * hs * hs;
  const double* vx = p_.vx.data(), *vy = p_.vy.data(), *vz = p_.vz.data();
  double* ax = p_.ax.data(), *ay = p_.ay.data(), *az = p_.az.data();
  const double scale = m * -20.0 * sigma / h2;
  const auto accelerations = [&](auto with_solids) {
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        const Vec xi(x[i]), yi(y[i]), zi(z[i]), vxi(vx[i]), vyi(vy[i]), vzi(vz[i]), pi(p_rho2[i]), rhoi(rho[i]);
        Vec sx(0.0), sy(0.0), sz(0.0);
        auto accumulate = [&](const double* xs, const double* ys, const double* zs, const std::uint32_t* j,
                              std::uint32_t count, Partner partner) {
          for (std::uint32_t q = 0; q < count; q += kLanes) {
            auto mask = simd::first_lanes<Vec>(count - q);
            const Vec dx = sep(xs, j + q, mask, xi, 0), dy = sep(ys, j + q, mask, yi, 1), dz = sep(zs, j + q, mask, zi, 2);
            const Vec r2 = dx * dx + dy * dy + dz * dz;
            mask = mask & (r2 < Vec(h2));
            Vec vr, pj, rhoj;
            if (partner == Partner::kFluid) {
              vr = (simd::gather(vx, j + q, mask) - vxi) * dx + (simd::gather(vy, j + q, mask) - vyi) * dy +
                   (simd::gather(vz, j + q, mask) - vzi) * dz;
              pj = simd::gather(p_rho2, j + q, mask);
              rhoj = simd::gather(rho, j + q, mask);
            } else if (partner == Partner::kSolid) {  // moving: v_b − v_i
              vr = (simd::gather(sb_.vx.data(), j + q, mask) - vxi) * dx + (simd::gather(sb_.vy.data(), j + q, mask) - vyi) * dy +
                   (simd::gather(sb_.vz.data(), j + q, mask) - vzi) * dz;
              pj = simd::gather(sb_p_over_rho2_.data(), j + q, mask);
              rhoj = simd::gather(sb_rho_.data(), j + q, mask);
            } else {
              vr = -(vxi * dx + vyi * dy + vzi * dz);
              pj = simd::gather(b_p_over_rho2_.data(), j + q, mask);
              rhoj = simd::gather(b_rho_.data(), j + q, mask);
            }
            const Vec t = Vec(1.0) - simd::vsqrt(r2) * Vec(inv_h);
            const Vec visc = Vec(alpha_c * hs) * simd::vmax(-vr, Vec(0.0)) / ((r2 + Vec(eta2)) * Vec(0.5) * (rhoi + rhoj));
            const Vec f = simd::select(mask, (pi + pj + visc) * (t * t * t), Vec(0.0));
            sx = sx + f * dx, sy = sy + f * dy, sz = sz + f * dz;
          }
        };
        accumulate(x, y, z, index + begin[i], begin[i + 1] - begin[i], Partner::kFluid);
        accumulate(bx, by, bz, fb_index_.data() + fb_begin_[i], fb_begin_[i + 1] - fb_begin_[i], Partner::kWall);
        if constexpr (with_solids)
          accumulate(sb_.x.data(), sb_.y.data(), sb_.z.data(), fs_index_.data() + fs_begin_[i], fs_begin_[i + 1] - fs_begin_[i],
                     Partner::kSolid);
        ax[i] = gv[0] + scale * simd::reduce_add(sx);
        ay[i] = gv[1] + scale * simd::reduce_add(sy);
        az[i] = gv[2] + scale * simd::reduce_add(sz);
      }
    }, 512);
  };
  if (solids_.empty()) {
    accelerations(std::false_type{});
  } else {
    accelerations(std::true_type{});
    sum_solid_forces();
  }
}

void SphSystem::solve_incompressible() {
  // IISPH (Ihmsen, Cornelis, Solenthaler, Horvath & Teschner 2014, Algorithm 1) with symplectic
  // Euler, whose x(t+dt) = x + dt v_adv + dt² a_p is what the equation assumes. Wall particles
  // count in the densities and push as fluid particles at rest would: -m (p_i/ρ_i² + p_b/ρ0²)
  // ∇W_ib with p_b Adami et al.'s extrapolation (as in the weakly compressible solver),
  // re-evaluated from every Jacobi iterate. Of it, 2 p_i/ρ_i² is implicit (in d_ii) and
  // p_b/ρ0² - p_i/ρ_i² lagged (in Σ d_ij p_j). Pushing with p_i alone (Akinci et al.) cancels
  // against the fluid side of a full kernel and does nothing where p_i = 0: the bottom corner
  // of a collapsing block, where the free surface meets the floor, sank through it at 4x the
  // weakly compressible step (measured, docs/models.md).
  const std::size_t n = p_.size();
  const double h = kernel_.h, h2 = h * h, m = mass_, rho0 = s_.rest_density, dt = s_.dt, dt2 = dt * dt;
  const double grad = -20.0 * kernel_.sigma / h2;  // dW/dr / r = grad (1 - q)³
  const double alpha_c = s_.viscosity * c_, hs = 0.5 * h, eta2 = 0.01 * hs * hs;
  const double* period = neighbors_.period();
  const std::uint32_t* begin = neighbors_.list().begin();
  const std::uint32_t* index = neighbors_.list().index();
  for (auto* a : {&vadv_[0], &vadv_[1], &vadv_[2], &dii_[0], &dii_[1], &dii_[2], &sum_dp_[0], &sum_dp_[1], &sum_dp_[2]})
    a->resize(n);
  rho_adv_.resize(n), aii_.resize(n), p_next_.resize(n);
  block_error_.resize((n + kErrorBlock - 1) / kErrorBlock);
  const double* rho = rho_.data();
  double* p = pressure_.data();
  // Every pass is vectorised over each particle's partners (8 lanes with AVX-512): f(list
  // position, lanes' mask, G (1 - q)³, d = x_j - x_i) for the lanes within the support, where
  // ∇_i W_ij = G (1 - q)³ d.
  const Separation sep{period, period[0] > 0 || period[1] > 0 || period[2] > 0};
  const double big_g = -grad, inv_h = 1.0 / h;
  const double* x = p_.x.data(), *y = p_.y.data(), *z = p_.z.data();
  const double* bx = b_.x.data(), *by = b_.y.data(), *bz = b_.z.data();
  auto lanes = [&](const double* xs, const double* ys, const double* zs, const std::uint32_t* j, std::uint32_t count,
                   std::size_t i, auto&& f) {
    const Vec xi(x[i]), yi(y[i]), zi(z[i]);
    for (std::uint32_t k = 0; k < count; k += kLanes) {
      auto mask = simd::first_lanes<Vec>(count - k);
      const Vec dx = sep(xs, j + k, mask, xi, 0), dy = sep(ys, j + k, mask, yi, 1), dz = sep(zs, j + k, mask, zi, 2);
      const Vec r2 = dx * dx + dy * dy + dz * dz;
      mask = mask & (r2 < Vec(h2)) & (r2 > Vec(0.0));
      const Vec t = Vec(1.0) - simd::vsqrt(r2) * Vec(inv_h);
      f(j + k, mask, simd::select(mask, Vec(big_g) * t * t * t, Vec(0.0)), dx, dy, dz);
    }
  };
  auto fluid = [&](std::size_t i, auto&& f) { lanes(x, y, z, index + begin[i], begin[i + 1] - begin[i], i, f); };
  auto walls = [&](std::size_t i, auto&& f) {
    lanes(bx, by, bz, fb_index_.data() + fb_begin_[i], fb_begin_[i + 1] - fb_begin_[i], i, f);
  };
  const double* vx = p_.vx.data(), *vy = p_.vy.data(), *vz = p_.vz.data();
  const Vec3 gv = gravity_now();
  // Advection (gravity, artificial viscosity) and d_ii.
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const Vec vxi(vx[i]), vyi(vy[i]), vzi(vz[i]), rhoi(rho[i]);
      Vec ax(0.0), ay(0.0), az(0.0), gx(0.0), gy(0.0), gz(0.0), wx(0.0), wy(0.0), wz(0.0);
      // Monaghan's Π_ij f for approaching pairs (v_ij · d < 0).
      auto visc = [&](Vec vr, Vec rhoj, Vec f, Vec r2) {
        return Vec(alpha_c * hs) * simd::vmax(-vr, Vec(0.0)) / ((r2 + Vec(eta2)) * Vec(0.5) * (rhoi + rhoj)) * f;
      };
      fluid(i, [&](const std::uint32_t* j, simd::Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        const Vec vr = (simd::gather(vx, j, mask) - vxi) * dx + (simd::gather(vy, j, mask) - vyi) * dy +
                       (simd::gather(vz, j, mask) - vzi) * dz;
        const Vec pf = visc(vr, simd::select(mask, simd::gather(rho, j, mask), rhoi), f, dx * dx + dy * dy + dz * dz);
        ax = ax + pf * dx, ay = ay + pf * dy, az = az + pf * dz;
        gx = gx + f * dx, gy = gy + f * dy, gz = gz + f * dz;
      });
      walls(i, [&](const std::uint32_t*, simd::Mask, Vec f, Vec dx, Vec dy, Vec dz) {
        const Vec vr = -(vxi * dx + vyi * dy + vzi * dz);
        const Vec pf = visc(vr, rhoi, f, dx * dx + dy * dy + dz * dz);
        ax = ax + pf * dx, ay = ay + pf * dy, az = az + pf * dz;
        wx = wx + f * dx, wy = wy + f * dy, wz = wz + f * dz;
      });
      const double c = dt2 * m / (rho[i] * rho[i]);
      const double a[3] = {gv[0] - m * simd::reduce_add(ax), gv[1] - m * simd::reduce_add(ay), gv[2] - m * simd::reduce_add(az)};
      const double v[3] = {vx[i], vy[i], vz[i]};
      const double sg[3] = {simd::reduce_add(gx), simd::reduce_add(gy), simd::reduce_add(gz)};
      const double sw[3] = {simd::reduce_add(wx), simd::reduce_add(wy), simd::reduce_add(wz)};
      for (int k = 0; k < 3; ++k) vadv_[k][i] = v[k] + dt * a[k], dii_[k][i] = -c * sg[k] - 2 * c * sw[k];
      p_.ax[i] = a[0], p_.ay[i] = a[1], p_.az[i] = a[2];  // the non-pressure part
    }
  }, 256);
  // Advected densities, a_ii = Σ m (d_ii - d_ji)·∇W_ij with d_ji = dt² m/ρ_i² ∇W_ij. The first
  // guess is the last step's pressure, whole: the paper's half of it lets a deep column's
  // hydrostatic pressure decay faster than a few Jacobi sweeps rebuild it (measured: the bottom
  // layer of a 28-layer block sank through the floor at 4x the weakly compressible step).
  const double* vax = vadv_[0].data(), *vay = vadv_[1].data(), *vaz = vadv_[2].data();
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const Vec uxi(vax[i]), uyi(vay[i]), uzi(vaz[i]), dxi(dii_[0][i]), dyi(dii_[1][i]), dzi(dii_[2][i]);
      const Vec c(dt2 * m / (rho[i] * rho[i]));
      Vec drho(0.0), aii(0.0);
      fluid(i, [&](const std::uint32_t* j, simd::Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        drho = drho + f * ((uxi - simd::gather(vax, j, mask)) * dx + (uyi - simd::gather(vay, j, mask)) * dy +
                           (uzi - simd::gather(vaz, j, mask)) * dz);
        aii = aii + f * (dxi * dx + dyi * dy + dzi * dz) - c * f * f * (dx * dx + dy * dy + dz * dz);
      });
      walls(i, [&](const std::uint32_t*, simd::Mask, Vec f, Vec dx, Vec dy, Vec dz) {
        drho = drho + f * (uxi * dx + uyi * dy + uzi * dz);
        aii = aii + f * (dxi * dx + dyi * dy + dzi * dz);
      });
      rho_adv_[i] = rho[i] + dt * m * simd::reduce_add(drho);
      aii_[i] = m * simd::reduce_add(aii);
    }
  }, 256);
  // Relaxed Jacobi until the mean and the largest predicted density errors are below theirs.
  const double omega = s_.relaxation;
  iterations_ = 0;
  const double* pb_rho2 = b_p_over_rho2_.data();
  // The sweeps: q_j = p_j/ρ_j²; w_j = d_jj p_j + Σ_k d_jk p_k, so that what p_j's neighbours do
  // to ρ_i needs 6 gathers a partner, not 10.
  q_.resize(n);
  for (int it = 0; it < s_.max_iterations; ++it) {
    boundary_pressures(p, gv);
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t k = b; k < e; ++k) q_[k] = p[k] / (rho[k] * rho[k]);
    });
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        Vec sx(0.0), sy(0.0), sz(0.0);
        fluid(i,
              [&](const std::uint32_t* j, simd::Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
                const Vec c = simd::gather(q_.data(), j, mask) * f;
                sx = sx + c * dx, sy = sy + c * dy, sz = sz + c * dz;
              });
        const Vec qi(q_[i]);
        walls(i,
              [&](const std::uint32_t* j, simd::Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
                const Vec c = simd::select(mask, simd::gather(pb_rho2, j, mask) - qi, Vec(0.0)) * f;
                sx = sx + c * dx, sy = sy + c * dy, sz = sz + c * dz;
              });
        const double scale = -dt2 * m;
        sum_dp_[0][i] = dii_[0][i] * p[i] + scale * simd::reduce_add(sx);
        sum_dp_[1][i] = dii_[1][i] * p[i] + scale * simd::reduce_add(sy);
        sum_dp_[2][i] = dii_[2][i] * p[i] + scale * simd::reduce_add(sz);
      }
    }, 256);
    // The density error decides when the iterations stop, so it is summed in an order fixed by
    // the particles alone (blocks of kErrorBlock, then the blocks in order), never by threads.
    const std::size_t blocks = (n + kErrorBlock - 1) / kErrorBlock;
    const double* w0 = sum_dp_[0].data(), *w1 = sum_dp_[1].data(), *w2 = sum_dp_[2].data();
    parallel_for(blocks, [&](std::size_t first_block, std::size_t end_block, int) {
      for (std::size_t block = first_block; block < end_block; ++block) {
        double error = 0, worst = 0;
        for (std::size_t i = block * kErrorBlock; i < std::min(n, (block + 1) * kErrorBlock); ++i) {
          // s: what every pressure but p_i does to ρ_i; with it ρ_i = ρ_adv + a_ii p_i + s. With
          // c_i = Σ_j d_ij p_j and g = f d: Σ_j m [(c_i - w_j)·d f + (dt² m/ρ_i²) p_i f² d·d]
          // over the fluid, Σ_b m c_i·d f over the walls.
          const double ci[3] = {w0[i] - dii_[0][i] * p[i], w1[i] - dii_[1][i] * p[i], w2[i] - dii_[2][i] * p[i]};
          const Vec cx(ci[0]), cy(ci[1]), cz(ci[2]), self(dt2 * m / (rho[i] * rho[i]) * p[i]);
          Vec acc(0.0);
          fluid(i,
                [&](const std::uint32_t* j, simd::Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
                  const Vec ux = cx - simd::gather(w0, j, mask), uy = cy - simd::gather(w1, j, mask),
                            uz = cz - simd::gather(w2, j, mask);
                  acc = acc + f * (ux * dx + uy * dy + uz * dz + self * f * (dx * dx + dy * dy + dz * dz));
                });
          walls(i,
                [&](const std::uint32_t*, simd::Mask, Vec f, Vec dx, Vec dy, Vec dz) {
                  acc = acc + f * (cx * dx + cy * dy + cz * dz);
                });
          const double s = m * simd::reduce_add(acc);
          const double rhs = rho0 - rho_adv_[i] - s;
          const double next = std::abs(aii_[i]) > 0 ? std::max(0.0, (1 - omega) * p[i] + omega / aii_[i] * rhs) : 0.0;
          p_next_[i] = next;
          if (next > 0) {
            const double e = std::abs(rho_adv_[i] + aii_[i] * p[i] + s - rho0) / rho0;  // by p^l
            error += e;
            worst = std::max(worst, e);
          }
        }
        block_error_[block] = {error, worst};
      }
    }, 1);
    double error = 0, worst = 0;
    for (std::size_t block = 0; block < blocks; ++block)
      error += block_error_[block][0], worst = std::max(worst, block_error_[block][1]);
    std::swap(pressure_, p_next_);
    p = pressure_.data();
    ++iterations_;
    solver_error_ = error / double(n);
    solver_max_error_ = worst;
    // The mean alone is not enough: in a deep column it is met while the bottom layers, a small
    // share of the particles, are still far from their pressure (they then sink into the floor).
    if (it >= 1 && solver_error_ < s_.density_tolerance && worst < s_.max_density_tolerance) break;
  }
  // Pressure accelerations, added to the others.
  boundary_pressures(p, gv);
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t k = b; k < e; ++k) q_[k] = p[k] / (rho[k] * rho[k]);
  });
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const Vec qi(q_[i]);
      Vec ax(0.0), ay(0.0), az(0.0);
      fluid(i, [&](const std::uint32_t* j, simd::Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        const Vec c = (qi + simd::gather(q_.data(), j, mask)) * f;
        ax = ax + c * dx, ay = ay + c * dy, az = az + c * dz;
      });
      walls(i, [&](const std::uint32_t* j, simd::Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        const Vec c = (qi + simd::gather(pb_rho2, j, mask)) * f;
        ax = ax + c * dx, ay = ay + c * dy, az = az + c * dz;
      });
      p_.ax[i] -= m * simd::reduce_add(ax), p_.ay[i] -= m * simd::reduce_add(ay), p_.az[i] -= m * simd::reduce_add(az);
    }
  }, 256);
}

void SphSystem::step() {
  kick_drift(p_, s_.dt, s_.domain, step_ + 1);
  ++step_;
  time_ += s_.dt;
  evaluate();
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
