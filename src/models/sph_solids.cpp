// Moving solids in the SPH fluid (the spheres of a World): sampled by boundary particles that
// move with them, found in the fluid's grid every step, pushed on by the fluid's pressure and
// viscosity and pushing back (docs/world.md, "Spheres in a fluid").

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/models/sph.hpp"
#include "sph_detail.hpp"

namespace cascade::models {

using sph_detail::kLanes;
using sph_detail::Separation;
using sph_detail::Vec;

namespace {

// The lattice points (spacing dx, one at the centre) nearest a ball's centre, as many as fill
// its volume (so that the fluid is kept out of the volume the ball really has: within 1.5 % from
// 2 spacings up, 6 % at 1.5), taken in whole sets of mirror images (±i, ±j, ±k) — a ball that
// is its own mirror image along every axis, so that water at rest pushes it neither sideways
// nor round (a set cut at one corner would) — of which those within `depth` of the outermost:
// what a fluid particle outside can reach.
std::vector<std::array<double, 3>> ball_samples(double radius, double dx, double depth) {
  const double wanted = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius / (dx * dx * dx);
  const int reach = static_cast<int>(std::ceil(radius / dx)) + 1;
  std::vector<std::array<int, 3>> sets;  // (|i|, |j|, |k|) by distance
  for (int k = 0; k <= reach; ++k)
    for (int j = 0; j <= reach; ++j)
      for (int i = 0; i <= reach; ++i) sets.push_back({i, j, k});
  const auto r2 = [](const std::array<int, 3>& c) { return long(c[0]) * c[0] + long(c[1]) * c[1] + long(c[2]) * c[2]; };
  std::sort(sets.begin(), sets.end(), [&](const auto& a, const auto& b) { return std::pair{r2(a), a} < std::pair{r2(b), b}; });
  const auto size = [](const std::array<int, 3>& c) { return (c[0] ? 2 : 1) * (c[1] ? 2 : 1) * (c[2] ? 2 : 1); };
  double count = 0;
  std::size_t taken = 0;
  while (taken < sets.size() && count + size(sets[taken]) <= wanted + 0.5 * size(sets[taken])) count += size(sets[taken++]);
  std::vector<std::array<double, 3>> out;
  if (taken == 0) return out;
  const double outer = std::sqrt(double(r2(sets[taken - 1]))) * dx;
  for (std::size_t t = 0; t < taken; ++t) {
    const std::array<int, 3>& c = sets[t];
    if (std::sqrt(double(r2(c))) * dx < outer - depth) continue;
    for (int sk : {-1, 1})
      for (int sj : {-1, 1})
        for (int si : {-1, 1}) {
          if ((!c[0] && si > 0) || (!c[1] && sj > 0) || (!c[2] && sk > 0)) continue;  // a zero has one sign
          out.push_back({si * c[0] * dx, sj * c[1] * dx, sk * c[2] * dx});
        }
  }
  return out;
}

}  // namespace

void SphSystem::set_solids(std::span<const Solid> solids) {
  check_solids(solids, "in the fluid");
  bool same = solids.size() == solids_.size();
  for (std::size_t k = 0; k < solids.size(); ++k) {
    const Solid& b = solids[k];
    if (!(b.radius >= 1.5 * s_.spacing))
      throw Error("sphere " + std::to_string(k) + " in the fluid has radius " + std::to_string(b.radius) +
                  " m, below 1.5 times the fluid's spacing " + std::to_string(s_.spacing) +
                  " m: the fluid cannot resolve it (a smaller spacing, or larger spheres)");
    same = same && solids_[k].radius == b.radius;
  }
  solids_.assign(solids.begin(), solids.end());
  if (!same) sample_solids();
  place_solids();
}

void SphSystem::sample_solids() {
  // One set of offsets per radius (a scene has few sizes), then every solid's samples in turn.
  std::vector<std::pair<double, std::vector<std::array<double, 3>>>> by_radius;
  sb_ = ParticleSet{};
  for (int a = 0; a < 3; ++a) sb_offset_[a].clear();
  solid_begin_.assign(1, 0);
  for (std::uint32_t k = 0; k < solids_.size(); ++k) {
    const double r = solids_[k].radius;
    auto it = std::find_if(by_radius.begin(), by_radius.end(), [&](const auto& e) { return e.first == r; });
    if (it == by_radius.end()) {
      by_radius.emplace_back(r, ball_samples(r, s_.spacing, kernel_.h + s_.spacing));
      it = by_radius.end() - 1;
    }
    for (const auto& o : it->second) {
      sb_.add(k, solids_[k].centre, {0, 0, 0});
      for (int a = 0; a < 3; ++a) sb_offset_[a].push_back(o[a]);
    }
    solid_begin_.push_back(static_cast<std::uint32_t>(sb_.size()));
  }
  const std::size_t ns = sb_.size();
  for (auto* a : {&sb_pressure_, &sb_p_over_rho2_, &sb_fx_, &sb_fy_, &sb_fz_}) a->assign(ns, 0.0);
  sb_rho_.assign(ns, s_.rest_density);
  solid_force_.assign(solids_.size(), Vec3{0, 0, 0});
  solid_torque_.assign(solids_.size(), Vec3{0, 0, 0});
}

void SphSystem::place_solids() {
  // x = c + o, v = v_c + ω × o, a = a_c (wrapped into the domain on periodic axes, where the
  // fluid's grid looks for them).
  const Box& box = s_.domain.box;
  parallel_for(sb_.size(), [&](std::size_t first, std::size_t end, int) {
    for (std::size_t q = first; q < end; ++q) {
      const Solid& b = solids_[sb_.id[q]];
      const Vec3 o{sb_offset_[0][q], sb_offset_[1][q], sb_offset_[2][q]};
      const Vec3 w = cross(b.spin, o);
      double x[3] = {b.centre[0] + o[0], b.centre[1] + o[1], b.centre[2] + o[2]};
      for (int a = 0; a < 3; ++a)
        if (s_.domain.periodic[a]) {
          const double length = box.max[a] - box.min[a];
          x[a] -= length * std::floor((x[a] - box.min[a]) / length);
        }
      sb_.x[q] = x[0], sb_.y[q] = x[1], sb_.z[q] = x[2];
      sb_.vx[q] = b.velocity[0] + w[0], sb_.vy[q] = b.velocity[1] + w[1], sb_.vz[q] = b.velocity[2] + w[2];
      sb_.ax[q] = b.acceleration[0], sb_.ay[q] = b.acceleration[1], sb_.az[q] = b.acceleration[2];
    }
  }, 1024);
}

void SphSystem::list_solids() {
  // Sample → fluid partners from the fluid's grid of the last build (the fluid has moved less
  // than skin / 2 since, so h + skin finds every partner within h), in grid order; then the
  // transpose, fluid → samples, in sample order. Every step: the solids move.
  const std::size_t ns = sb_.size(), n = p_.size();
  const double reach = kernel_.h + skin_;
  const UniformGrid& grid = neighbors_.grid();
  sph_detail::build_rows(ns, sf_begin_, sf_index_, 256, [&](std::size_t q, auto&& add) {
    grid.for_each_near(sb_.x[q], sb_.y[q], sb_.z[q], reach, [&](const PairGeometry& g) { add(g.j); });
  });
  sph_detail::transpose_rows(ns, n, sf_begin_.data(), sf_index_.data(), fs_begin_, fs_index_, fs_cursor_);
  // The walls' samples (fixed, in their grid's slot order) and the other solids' within h.
  solids_grid_.build(sb_.x, sb_.y, sb_.z, model_grid_spec(kernel_.h, s_.domain));
  const std::span<const std::uint32_t> sample_of = solids_grid_.sorted_order();
  const double h = kernel_.h;
  sph_detail::build_rows(ns, sw_begin_, sw_index_, 256, [&](std::size_t q, auto&& add) {
    if (b_.size() > 0) boundary_grid_.for_each_near(sb_.x[q], sb_.y[q], sb_.z[q], h, [&](const PairGeometry& g) { add(g.j); });
  });
  sph_detail::build_rows(ns, ss_begin_, ss_index_, 256, [&](std::size_t q, auto&& add) {
    solids_grid_.for_each_near(sb_.x[q], sb_.y[q], sb_.z[q], h, [&](const PairGeometry& g) {
      const std::uint32_t j = sample_of[g.j];
      if (sb_.id[j] != sb_.id[q]) add(j);
    });
  });
}

void SphSystem::solid_pressures(const double* p, const Vec3& gv) {
  const Separation sep{neighbors_.period(), neighbors_.period()[0] > 0 || neighbors_.period()[1] > 0 ||
                                                neighbors_.period()[2] > 0};
  const sph_detail::FluidAt fluid{p_.x.data(), p_.y.data(), p_.z.data(), rho_.data(), p, kernel_.h, s_.rest_density,
                                  eos_b_, false, sep};
  sph_detail::BoundaryPressures solids{sb_.x.data(), sb_.y.data(), sb_.z.data(), sb_.ax.data(), sb_.ay.data(),
                                       sb_.az.data(), sf_begin_.data(), sf_index_.data(), sb_pressure_.data(),
                                       sb_rho_.data(), sb_p_over_rho2_.data(), sb_.size()};
  sph_detail::extrapolate_pressures(fluid, solids, gv);
}

void SphSystem::sum_solid_forces() {
  // What each sample does to its fluid partners (evaluate's pair term, pressure and viscosity),
  // reversed: F_q = -m a_iq m summed over i, here from q's side (d = x_i - x_q). Then per solid
  // in sample order: the same bits on any thread count.
  const double h = kernel_.h, h2 = h * h, inv_h = 1.0 / h, m = mass_;
  const double alpha_c = s_.viscosity * c_, hs = 0.5 * h, eta2 = 0.01 * hs * hs;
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
        const Vec t = Vec(1.0) - simd::vsqrt(r2) * Vec(inv_h);
        const Vec visc = Vec(alpha_c * hs) * simd::vmax(-vr, Vec(0.0)) / ((r2 + Vec(eta2)) * Vec(0.5) * (rhoq + rhoj));
        const Vec f = simd::select(mask, (pq + pj + visc) * (t * t * t), Vec(0.0));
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

}  // namespace cascade::models
