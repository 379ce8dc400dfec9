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

}  // namespace cascade::models
