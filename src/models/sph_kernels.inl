// SPH's loops over each particle's partners (densities, pressures, accelerations, the IISPH
// sweeps, the wall and solid pressures and forces) for one SIMD target: included by
// sph_forces.cpp once per target (core/simd_foreach_target.inl), every function compiled for
// that target. Eight partners at a time on every target (simd::Vec8), so that each sum closes
// with the same tree and the state has the same bits whichever target runs. No guard.

namespace cascade {
namespace CASCADE_SIMD_NS {

namespace simd {
#include "cascade/core/simd_lanes.inl"
}  // namespace simd
#include "cascade/models/sph_law.inl"

namespace sph_lanes {

using Vec = simd::Vec8;
using Mask = simd::Mask8;
inline constexpr std::uint32_t kLanes = Vec::kLanes;

enum class Partner { kFluid, kWall, kSolid };

// x_j - x_i over a run of list entries: gathered, wrapped on periodic axes.
struct Separation {
  const double* period;
  bool periodic;
  Vec operator()(const double* xs, const std::uint32_t* j, Mask m, Vec xi, int axis) const {
    Vec d = simd::gather(xs, j, m) - xi;
    if (periodic && period[axis] > 0) d = d - Vec(period[axis]) * simd::vround(d * Vec(1.0 / period[axis]));
    return d;
  }
};

// Adami, Hu & Adams 2012, eq. 27: the fluid's pressure Shepard-interpolated to each boundary
// particle plus the head between them, ρ_f (g − a_b)·(x_b − x_f); its density from the inverse
// equation of state. A wall then pushes as the fluid beside it would, also where that fluid's
// own pressure is 0 (a free surface meeting a wall).
struct FluidAt {
  const double *x, *y, *z, *rho, *p;
  double h, rest_density, eos_b;
  bool incompressible;
  Separation sep;
};

inline void extrapolate_pressures(const FluidAt& f, const models::sph_detail::BoundaryPressures& b, const Vec3& gv) {
  const double h2 = f.h * f.h;
  const sph::PairLaw law{h2, 1.0 / f.h, 0.0, 0.0};
  parallel_for(b.count, [&](std::size_t first, std::size_t end, int) {
    for (std::size_t q = first; q < end; ++q) {
      const Vec xb(b.bx[q]), yb(b.by[q]), zb(b.bz[q]);
      const double g[3] = {b.ax ? gv[0] - b.ax[q] : gv[0], b.ay ? gv[1] - b.ay[q] : gv[1], b.az ? gv[2] - b.az[q] : gv[2]};
      Vec sw(0.0), sp(0.0), sg(0.0);
      const std::uint32_t* j = b.index + b.begin[q];
      const std::uint32_t count = b.begin[q + 1] - b.begin[q];
      for (std::uint32_t k = 0; k < count; k += kLanes) {
        auto mask = simd::first_lanes<Vec>(count - k);
        const Vec dx = f.sep(f.x, j + k, mask, xb, 0), dy = f.sep(f.y, j + k, mask, yb, 1), dz = f.sep(f.z, j + k, mask, zb, 2);
        const Vec r2 = dx * dx + dy * dy + dz * dz;
        mask = mask & (r2 < Vec(h2));
        const Vec w = simd::select(mask, sph::kernel_shape(r2, law), Vec(0.0));
        sw = sw + w;
        sp = sp + simd::gather(f.p, j + k, mask) * w;
        // g · (x_b - x_f) = -g · d
        sg = sg - simd::gather(f.rho, j + k, mask) * (Vec(g[0]) * dx + Vec(g[1]) * dy + Vec(g[2]) * dz) * w;
      }
      models::sph_wall_state(simd::reduce_add(sw), simd::reduce_add(sp), simd::reduce_add(sg), f.rest_density, f.eos_b,
                             f.incompressible, b.pressure[q], b.rho[q], b.p_over_rho2[q]);
    }
  }, 256);
}

}  // namespace sph_lanes
}  // namespace CASCADE_SIMD_NS

namespace models {

template <>
void SphSystem::boundary_pressures<CASCADE_SIMD_TARGET>(const double* p, const Vec3& gv) {
  namespace simd = ::cascade::CASCADE_SIMD_NS::simd;
  using namespace ::cascade::CASCADE_SIMD_NS::sph_lanes;
  const Separation sep{neighbors_.period(), neighbors_.period()[0] > 0 || neighbors_.period()[1] > 0 ||
                                                neighbors_.period()[2] > 0};
  const FluidAt fluid{p_.x.data(), p_.y.data(), p_.z.data(), rho_.data(), p, kernel_.h, s_.rest_density,
                                  eos_b_, s_.solver == SphSettings::Solver::kIisph, sep};
  sph_detail::BoundaryPressures walls{b_.x.data(), b_.y.data(), b_.z.data(), nullptr, nullptr, nullptr,
                                      bf_begin_.data(), bf_index_.data(), b_pressure_.data(), b_rho_.data(),
                                      b_p_over_rho2_.data(), b_.size()};
  extrapolate_pressures(fluid, walls, gv);
}

template <>
void SphSystem::solid_pressures<CASCADE_SIMD_TARGET>(const double* p, const Vec3& gv) {
  namespace simd = ::cascade::CASCADE_SIMD_NS::simd;
  using namespace ::cascade::CASCADE_SIMD_NS::sph_lanes;
  const Separation sep{neighbors_.period(), neighbors_.period()[0] > 0 || neighbors_.period()[1] > 0 ||
                                                neighbors_.period()[2] > 0};
  const FluidAt fluid{p_.x.data(), p_.y.data(), p_.z.data(), rho_.data(), p, kernel_.h, s_.rest_density,
                                  eos_b_, false, sep};
  sph_detail::BoundaryPressures solids{sb_.x.data(), sb_.y.data(), sb_.z.data(), sb_.ax.data(), sb_.ay.data(),
                                       sb_.az.data(), sf_begin_.data(), sf_index_.data(), sb_pressure_.data(),
                                       sb_rho_.data(), sb_p_over_rho2_.data(), sb_.size()};
  extrapolate_pressures(fluid, solids, gv);
}

template <>
void SphSystem::sum_solid_forces<CASCADE_SIMD_TARGET>() {
  namespace simd = ::cascade::CASCADE_SIMD_NS::simd;
  using namespace ::cascade::CASCADE_SIMD_NS::sph_lanes;
  // What each sample does to its fluid partners (evaluate's pair term, pressure and viscosity),
  // reversed: F_q = -m a_iq m summed over i, here from q's side (d = x_i - x_q). Then per solid
  // in sample order: the same bits on any thread count.
  const double h = kernel_.h, h2 = h * h, inv_h = 1.0 / h, m = mass_;
  const double alpha_c = s_.viscosity * c_, hs = 0.5 * h, eta2 = 0.01 * hs * hs;
  const ::cascade::CASCADE_SIMD_NS::sph::PairLaw law{h2, inv_h, alpha_c * hs, eta2};
  const double scale = m * m * -20.0 * kernel_.sigma / h2;
  const Separation sep{neighbors_.period(), neighbors_.period()[0] > 0 || neighbors_.period()[1] > 0 ||
                                                neighbors_.period()[2] > 0};
  const double* x = p_.x.data(), *y = p_.y.data(), *z = p_.z.data();
  const double* vx = p_.vx.data(), *vy = p_.vy.data(), *vz = p_.vz.data();
  const double* rho = rho_.data(), *p_rho2 = p_over_rho2_.data();
  parallel_for(sb_.size(), [&](std::size_t first, std::size_t end, int) {
    for (std::size_t q = first; q < end; ++q) {
      const Vec xq(sb_.x[q]), yq(sb_.y[q]), zq(sb_.z[q]), vxq(sb_.vx[q]), vyq(sb_.vy[q]), vzq(sb_.vz[q]);
      const Vec pq(sb_p_over_rho2_[q]), rhoq(sb_rho_[q]);
      Vec sx(0.0), sy(0.0), sz(0.0);
      const std::uint32_t* j = sf_index_.data() + sf_begin_[q];
      const std::uint32_t count = sf_begin_[q + 1] - sf_begin_[q];
      for (std::uint32_t k = 0; k < count; k += kLanes) {
        auto mask = simd::first_lanes<Vec>(count - k);
        const Vec dx = sep(x, j + k, mask, xq, 0), dy = sep(y, j + k, mask, yq, 1), dz = sep(z, j + k, mask, zq, 2);
        const Vec r2 = dx * dx + dy * dy + dz * dz;
        mask = mask & (r2 < Vec(h2));
        const Vec vr = (simd::gather(vx, j + k, mask) - vxq) * dx + (simd::gather(vy, j + k, mask) - vyq) * dy +
                       (simd::gather(vz, j + k, mask) - vzq) * dz;
        const Vec pj = simd::gather(p_rho2, j + k, mask), rhoj = simd::gather(rho, j + k, mask);
        const Vec f = simd::select(mask, ::cascade::CASCADE_SIMD_NS::sph::pair_push(pq, pj, rhoq, rhoj, vr, r2, law), Vec(0.0));
        sx = sx + f * dx, sy = sy + f * dy, sz = sz + f * dz;
      }
      // Where no fluid fits between this solid and a wall or another solid, they push on each
      // other with their pressures (the pressure term alone: friction is the contact law's).
      const auto boundary = [&](const double* bx, const double* by, const double* bz, const double* b_p_rho2,
                                const std::uint32_t* jb, std::uint32_t nb) {
        for (std::uint32_t k = 0; k < nb; k += kLanes) {
          auto mask = simd::first_lanes<Vec>(nb - k);
          const Vec dx = sep(bx, jb + k, mask, xq, 0), dy = sep(by, jb + k, mask, yq, 1), dz = sep(bz, jb + k, mask, zq, 2);
          const Vec r2 = dx * dx + dy * dy + dz * dz;
          mask = mask & (r2 < Vec(h2));
          const Vec t = Vec(1.0) - simd::vsqrt(r2) * Vec(inv_h);
          const Vec f = simd::select(mask, (pq + simd::gather(b_p_rho2, jb + k, mask)) * (t * t * t), Vec(0.0));
          sx = sx + f * dx, sy = sy + f * dy, sz = sz + f * dz;
        }
      };
      boundary(b_.x.data(), b_.y.data(), b_.z.data(), b_p_over_rho2_.data(), sw_index_.data() + sw_begin_[q],
               sw_begin_[q + 1] - sw_begin_[q]);
      boundary(sb_.x.data(), sb_.y.data(), sb_.z.data(), sb_p_over_rho2_.data(), ss_index_.data() + ss_begin_[q],
               ss_begin_[q + 1] - ss_begin_[q]);
      sb_fx_[q] = scale * simd::reduce_add(sx);
      sb_fy_[q] = scale * simd::reduce_add(sy);
      sb_fz_[q] = scale * simd::reduce_add(sz);
    }
  }, 256);
  for (std::size_t k = 0; k < solids_.size(); ++k) {
    Vec3 f{0, 0, 0}, t{0, 0, 0};
    for (std::uint32_t q = solid_begin_[k]; q < solid_begin_[k + 1]; ++q) {
      const Vec3 fq{sb_fx_[q], sb_fy_[q], sb_fz_[q]};
      const Vec3 tq = cross(Vec3{sb_offset_[0][q], sb_offset_[1][q], sb_offset_[2][q]}, fq);
      for (int a = 0; a < 3; ++a) f[a] += fq[a], t[a] += tq[a];
    }
    solid_force_[k] = f, solid_torque_[k] = t;
  }
}

template <>
void SphSystem::solve_incompressible<CASCADE_SIMD_TARGET>() {
  namespace simd = ::cascade::CASCADE_SIMD_NS::simd;
  using namespace ::cascade::CASCADE_SIMD_NS::sph_lanes;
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
  // Every pass is vectorised over each particle's partners (eight lanes on every target): f(list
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
      fluid(i, [&](const std::uint32_t* j, Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        const Vec vr = (simd::gather(vx, j, mask) - vxi) * dx + (simd::gather(vy, j, mask) - vyi) * dy +
                       (simd::gather(vz, j, mask) - vzi) * dz;
        const Vec pf = visc(vr, simd::select(mask, simd::gather(rho, j, mask), rhoi), f, dx * dx + dy * dy + dz * dz);
        ax = ax + pf * dx, ay = ay + pf * dy, az = az + pf * dz;
        gx = gx + f * dx, gy = gy + f * dy, gz = gz + f * dz;
      });
      walls(i, [&](const std::uint32_t*, Mask, Vec f, Vec dx, Vec dy, Vec dz) {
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
      fluid(i, [&](const std::uint32_t* j, Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        drho = drho + f * ((uxi - simd::gather(vax, j, mask)) * dx + (uyi - simd::gather(vay, j, mask)) * dy +
                           (uzi - simd::gather(vaz, j, mask)) * dz);
        aii = aii + f * (dxi * dx + dyi * dy + dzi * dz) - c * f * f * (dx * dx + dy * dy + dz * dz);
      });
      walls(i, [&](const std::uint32_t*, Mask, Vec f, Vec dx, Vec dy, Vec dz) {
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
    boundary_pressures<CASCADE_SIMD_TARGET>(p, gv);
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t k = b; k < e; ++k) q_[k] = p[k] / (rho[k] * rho[k]);
    });
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        Vec sx(0.0), sy(0.0), sz(0.0);
        fluid(i,
              [&](const std::uint32_t* j, Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
                const Vec c = simd::gather(q_.data(), j, mask) * f;
                sx = sx + c * dx, sy = sy + c * dy, sz = sz + c * dz;
              });
        const Vec qi(q_[i]);
        walls(i,
              [&](const std::uint32_t* j, Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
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
                [&](const std::uint32_t* j, Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
                  const Vec ux = cx - simd::gather(w0, j, mask), uy = cy - simd::gather(w1, j, mask),
                            uz = cz - simd::gather(w2, j, mask);
                  acc = acc + f * (ux * dx + uy * dy + uz * dz + self * f * (dx * dx + dy * dy + dz * dz));
                });
          walls(i,
                [&](const std::uint32_t*, Mask, Vec f, Vec dx, Vec dy, Vec dz) {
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
  boundary_pressures<CASCADE_SIMD_TARGET>(p, gv);
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t k = b; k < e; ++k) q_[k] = p[k] / (rho[k] * rho[k]);
  });
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const Vec qi(q_[i]);
      Vec ax(0.0), ay(0.0), az(0.0);
      fluid(i, [&](const std::uint32_t* j, Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        const Vec c = (qi + simd::gather(q_.data(), j, mask)) * f;
        ax = ax + c * dx, ay = ay + c * dy, az = az + c * dz;
      });
      walls(i, [&](const std::uint32_t* j, Mask mask, Vec f, Vec dx, Vec dy, Vec dz) {
        const Vec c = (qi + simd::gather(pb_rho2, j, mask)) * f;
        ax = ax + c * dx, ay = ay + c * dy, az = az + c * dz;
      });
      p_.ax[i] -= m * simd::reduce_add(ax), p_.ay[i] -= m * simd::reduce_add(ay), p_.az[i] -= m * simd::reduce_add(az);
    }
  }, 256);
}

template <>
void SphSystem::forces<CASCADE_SIMD_TARGET>() {
  namespace simd = ::cascade::CASCADE_SIMD_NS::simd;
  namespace sph = ::cascade::CASCADE_SIMD_NS::sph;
  using namespace ::cascade::CASCADE_SIMD_NS::sph_lanes;
  const double h = kernel_.h, h2 = h * h, inv_h = 1.0 / h;
  const double alpha_c = s_.viscosity * c_, hs = 0.5 * h, eta2 = 0.01 * hs * hs;
  const sph::PairLaw law{h2, inv_h, alpha_c * hs, eta2};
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
      sum = sum + simd::select(mask, sph::kernel_shape(r2, law), Vec(0.0));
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
        p[i] = models::sph_tait(rho[i], rho0, B);
        p_rho2[i] = p[i] / (rho[i] * rho[i]);
      }
    }, 512);
  };
  solids_.empty() ? densities(std::false_type{}) : densities(std::true_type{});
  if (incompressible) {
    solve_incompressible<CASCADE_SIMD_TARGET>();
    return;
  }
  const Vec3 gv = gravity_now();
  boundary_pressures<CASCADE_SIMD_TARGET>(p, gv);
  if (!solids_.empty()) solid_pressures<CASCADE_SIMD_TARGET>(p, gv);
  // Accelerations: symmetric pressure gradient and artificial viscosity (Monaghan 1992) for
  // approaching pairs, branch-free; dW/dr / r = -20 σ (1 - q)³ / h². Walls: velocity 0.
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
            const Vec f = simd::select(mask, sph::pair_push(pi, pj, rhoi, rhoj, vr, r2, law), Vec(0.0));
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
    sum_solid_forces<CASCADE_SIMD_TARGET>();
  }
}

}  // namespace models
}  // namespace cascade
