#include "cascade/models/vortex.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"

namespace cascade::models {

void Vortons::add(std::uint32_t id, const Vec3& x, const Vec3& alpha, double t) {
  p.add(id, x, {0, 0, 0});
  ax.push_back(alpha[0]), ay.push_back(alpha[1]), az.push_back(alpha[2]);
  temperature.push_back(t);
}

namespace {

constexpr double kInv4Pi = 0.25 / std::numbers::pi;

// The influence of one vorton (strength a at y) on a target (x, strength b): velocity,
// stretching (b·∇)u, with the Rosenhead–Moore kernel u = (1/4π) a × r / (r² + σ²)^{3/2}.
struct Influence {
  double u[3] = {0, 0, 0}, s[3] = {0, 0, 0};
  void add(const double* r, const double* a, const double* b, double sigma2, bool stretch) {
    const double q = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + sigma2;
    const double g = kInv4Pi / (q * std::sqrt(q));
    const double axr[3] = {a[1] * r[2] - a[2] * r[1], a[2] * r[0] - a[0] * r[2], a[0] * r[1] - a[1] * r[0]};
    for (int k = 0; k < 3; ++k) u[k] += g * axr[k];
    if (!stretch) return;
    // (b·∇)(a × r g) = (a × b) g + (a × r)(b·r) g', g' r = -3 r g / q.
    const double axb[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    const double br = b[0] * r[0] + b[1] * r[1] + b[2] * r[2];
    for (int k = 0; k < 3; ++k) s[k] += g * (axb[k] - 3.0 * br / q * axr[k]);
  }
  // The velocity of a cell's vortons beyond its aggregate: with d_j = x_j - c and the first
  // moment M_ab = Σ α_a d_b, -Σ (d_j·∇)K × α_j = -g D + 3 (g/q) r × (M r), D = Σ d_j × α_j.
  void add_dipole(const double* r, const double* m, double sigma2) {
    const double q = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + sigma2;
    const double g = kInv4Pi / (q * std::sqrt(q));
    // D_k = ε_kbc d_b α_c = ε_kbc M_cb
    const double D[3] = {m[3 * 2 + 1] - m[3 * 1 + 2], m[3 * 0 + 2] - m[3 * 2 + 0], m[3 * 1 + 0] - m[3 * 0 + 1]};
    const double mr[3] = {m[0] * r[0] + m[1] * r[1] + m[2] * r[2], m[3] * r[0] + m[4] * r[1] + m[5] * r[2],
                          m[6] * r[0] + m[7] * r[1] + m[8] * r[2]};
    const double rxm[3] = {r[1] * mr[2] - r[2] * mr[1], r[2] * mr[0] - r[0] * mr[2], r[0] * mr[1] - r[1] * mr[0]};
    for (int k = 0; k < 3; ++k) u[k] += -g * D[k] + 3.0 * g / q * rxm[k];
  }
};

}  // namespace

VortexSystem::VortexSystem(VortexSettings settings, Vortons vortons) : s_(std::move(settings)), v_(std::move(vortons)) {
  if (!(s_.dt > 0)) throw Error("[simulation] dt must be positive");
  if (!(s_.core > 0)) throw Error("[model] core must be positive");
  if (!(s_.volume > 0)) throw Error("[model] volume must be positive");
  if (!(s_.viscosity >= 0) || !(s_.cooling >= 0)) throw Error("[model] viscosity and cooling must be >= 0");
  if (s_.grid_cells < 1 || s_.grid_cells > 4096) throw Error("[model] grid_cells must lie in 1 .. 4096");
  if (v_.size() == 0) throw Error("no vortons: add [[vortons]] or [[rings]]");
  const std::size_t n = v_.size();
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      const double x = a == 0 ? v_.p.x[i] : a == 1 ? v_.p.y[i] : v_.p.z[i];
      if (!(x >= s_.domain.box.min[a] && x <= s_.domain.box.max[a]))
        throw Error("vorton " + std::to_string(v_.p.id[i]) + " lies outside the domain");
    }
  u0_.resize(n), a0_.resize(n), u1_.resize(n), a1_.resize(n);
  mid_ = v_;
  rates(v_.p.x.data(), v_.p.y.data(), v_.p.z.data(), v_.ax.data(), v_.ay.data(), v_.az.data(), v_.temperature.data(), u0_,
        a0_, s_.sum);
  for (std::size_t i = 0; i < n; ++i) v_.p.vx[i] = u0_[i][0], v_.p.vy[i] = u0_[i][1], v_.p.vz[i] = u0_[i][2];
  if (!s_.passive.emitters.empty()) {
    if (s_.velocity_cells < 2 || s_.velocity_cells > 512) throw Error("[model] velocity_cells must lie in 2 .. 512");
    FireSettings f = s_.passive;
    f.dt = s_.dt;
    f.domain.box = s_.domain.box;
    f.gravity = s_.gravity;
    passive_ = std::make_unique<FireSystem>(f);
    passive_->set_air_field(&field_);
  }
  const double ratio = s_.dt / critical_time_step();
  if (ratio > kMaxRatio && !s_.allow_large_dt)
    throw Error("dt = " + std::to_string(s_.dt) + " s is " + std::to_string(ratio) +
                " of min(core / fastest speed, volume / strongest vorton) = " + std::to_string(critical_time_step()) +
                " s; the limit is " + std::to_string(kMaxRatio) + " (dt <= " +
                std::to_string(kMaxRatio * critical_time_step()) + " s), or set force_dt = true");
}

double VortexSystem::critical_time_step() const {
  // The time a vorton takes to cross its core, and one turn of the strongest vorticity
  // ω = |α| / V: short waves on a filament rotate that fast, and the midpoint rule is only
  // stable for dt ω below about 1 (kMaxRatio of this, measured on the ring).
  double vmax = 0, amax = 0;
  for (std::size_t i = 0; i < v_.size(); ++i) {
    vmax = std::max(vmax, std::sqrt(v_.p.vx[i] * v_.p.vx[i] + v_.p.vy[i] * v_.p.vy[i] + v_.p.vz[i] * v_.p.vz[i]));
    amax = std::max(amax, std::sqrt(v_.ax[i] * v_.ax[i] + v_.ay[i] * v_.ay[i] + v_.az[i] * v_.az[i]));
  }
  return std::min(vmax > 0 ? s_.core / vmax : 1e300, amax > 0 ? s_.volume / amax : 1e300);
}

void VortexSystem::fit_grid(const double* x, const double* y, const double* z) const {
  const std::size_t n = v_.size();
  // The grid fitted to the vortons' extent (the thesis' dynamic grid): grid_cells along the
  // longest side; with viscosity at least 3 σ, so that the PSE kernel (e^{-9} there) fits.
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < n; ++i) {
    const double p[3] = {x[i], y[i], z[i]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], s_.core});
  cell_ = extent / s_.grid_cells;
  if (s_.viscosity > 0) cell_ = std::max(cell_, 3.0 * s_.core);
  GridSpec spec;
  spec.cell_size = cell_;
  spec.max_cells = std::max<std::size_t>(std::size_t(s_.grid_cells) * s_.grid_cells * s_.grid_cells, 8 * n);
  grid_.build({x, n}, {y, n}, {z, n}, spec);
  cell_ = std::max({grid_.cell_edge()[0], grid_.cell_edge()[1], grid_.cell_edge()[2]});
}

void VortexSystem::rates(const double* x, const double* y, const double* z, const double* a0, const double* a1,
                         const double* a2, const double* temp, std::vector<Vec3>& du, std::vector<Vec3>& da,
                         VortexSum sum) const {
  const std::size_t n = v_.size();
  const double sigma2 = s_.core * s_.core;
  const bool stretch = s_.stretching;
  const double nu = s_.viscosity, eps2 = sigma2, V = s_.volume;
  const double pse = nu * V / eps2 * 4.0 / (std::pow(std::numbers::pi, 1.5) * s_.core * sigma2);  // ν V/ε² η_ε(0)
  const double g = std::sqrt(s_.gravity[0] * s_.gravity[0] + s_.gravity[1] * s_.gravity[1] + s_.gravity[2] * s_.gravity[2]);
  const Vec3 up = g > 0 ? Vec3{-s_.gravity[0] / g, -s_.gravity[1] / g, -s_.gravity[2] / g} : Vec3{0, 0, 0};
  const double buoy = g > 0 ? g / s_.ambient_temperature : 0.0;
  const double gauss = 1.0 / (std::pow(std::numbers::pi, 1.5) * s_.core * sigma2);  // W(0) of the gradient kernel
  // Local terms (PSE, buoyancy) need all partners within a few σ: the 27 cells hold them.
  auto local = [&](std::size_t i, std::size_t j, const double* r, double* out) {
    const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    const double e = std::exp(-r2 / eps2);
    if (nu > 0) {
      out[0] += pse * e * (a0[j] - a0[i]), out[1] += pse * e * (a1[j] - a1[i]), out[2] += pse * e * (a2[j] - a2[i]);
    }
    if (buoy > 0) {
      // ∇T_i ≈ Σ V (T_j - T_i) ∇_i W, ∇_i W = -2 r_ij / σ² W with r = x_i - x_j; the source is
      // V (g/T_a) ∇T × up.
      const double w = -2.0 / sigma2 * gauss * e * V * (temp[j] - temp[i]);
      const double grad[3] = {w * r[0], w * r[1], w * r[2]};
      out[0] += V * buoy * (grad[1] * up[2] - grad[2] * up[1]);
      out[1] += V * buoy * (grad[2] * up[0] - grad[0] * up[2]);
      out[2] += V * buoy * (grad[0] * up[1] - grad[1] * up[0]);
    }
  };
  if (sum == VortexSum::kDirect) {
    parallel_for(n, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        Influence f;
        double loc[3] = {0, 0, 0};
        const double bi[3] = {a0[i], a1[i], a2[i]};
        for (std::size_t j = 0; j < n; ++j) {
          const double r[3] = {x[i] - x[j], y[i] - y[j], z[i] - z[j]};
          const double aj[3] = {a0[j], a1[j], a2[j]};
          f.add(r, aj, bi, sigma2, stretch);
          if (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < 36 * eps2) local(i, j, r, loc);
        }
        du[i] = {f.u[0], f.u[1], f.u[2]};
        da[i] = {f.s[0] + loc[0], f.s[1] + loc[1], f.s[2] + loc[2]};
      }
    }, 64);
    return;
  }
  fit_grid(x, y, z);
  const auto dims = grid_.dims();
  const std::size_t cells = grid_.cell_count();
  // Far field: each occupied cell as one vorton of the summed strength at its |α|-weighted centre.
  const bool far = sum == VortexSum::kGridFarField;
  if (far) {
    cells_.resize(cells);
    occupied_.clear();
    for (std::size_t c = 0; c < cells; ++c) {
      const std::uint32_t b = grid_.cell_begin(c), e = grid_.cell_end(c);
      if (b == e) continue;
      CellSum cs{0, 0, 0, {0, 0, 0}, 0, {0, 0, 0, 0, 0, 0, 0, 0, 0}};
      for (std::uint32_t s = b; s < e; ++s) {
        const std::uint32_t j = grid_.original_index(s);
        const double w = std::sqrt(a0[j] * a0[j] + a1[j] * a1[j] + a2[j] * a2[j]);
        cs.x += w * x[j], cs.y += w * y[j], cs.z += w * z[j], cs.t_weight += w;
        cs.a[0] += a0[j], cs.a[1] += a1[j], cs.a[2] += a2[j];
      }
      if (cs.t_weight > 0) cs.x /= cs.t_weight, cs.y /= cs.t_weight, cs.z /= cs.t_weight;
      for (std::uint32_t s = b; s < e; ++s) {
        const std::uint32_t j = grid_.original_index(s);
        const double d[3] = {x[j] - cs.x, y[j] - cs.y, z[j] - cs.z}, a[3] = {a0[j], a1[j], a2[j]};
        for (int p = 0; p < 3; ++p)
          for (int q = 0; q < 3; ++q) cs.m[3 * p + q] += a[p] * d[q];
      }
      cells_[c] = cs;
      occupied_.push_back(static_cast<std::uint32_t>(c));
    }
  }
  const std::uint32_t nx = dims[0], ny = dims[1], nz = dims[2];
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const std::uint32_t c = grid_.cell_of(x[i], y[i], z[i]);
      const std::uint32_t cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
      Influence f;
      double loc[3] = {0, 0, 0};
      const double bi[3] = {a0[i], a1[i], a2[i]};
      for (std::uint32_t kz = cz > 0 ? cz - 1 : 0; kz <= std::min(cz + 1, nz - 1); ++kz)
        for (std::uint32_t ky = cy > 0 ? cy - 1 : 0; ky <= std::min(cy + 1, ny - 1); ++ky)
          for (std::uint32_t kx = cx > 0 ? cx - 1 : 0; kx <= std::min(cx + 1, nx - 1); ++kx) {
            const std::size_t cc = kx + std::size_t(nx) * (ky + std::size_t(ny) * kz);
            for (std::uint32_t s = grid_.cell_begin(cc); s < grid_.cell_end(cc); ++s) {
              const std::uint32_t j = grid_.original_index(s);
              const double r[3] = {x[i] - x[j], y[i] - y[j], z[i] - z[j]};
              const double aj[3] = {a0[j], a1[j], a2[j]};
              f.add(r, aj, bi, sigma2, stretch);
              local(i, j, r, loc);
            }
          }
      if (far)
        for (std::uint32_t oc : occupied_) {
          const std::uint32_t ox = oc % nx, oy = (oc / nx) % ny, oz = oc / (nx * ny);
          if (ox + 1 >= cx && ox <= cx + 1 && oy + 1 >= cy && oy <= cy + 1 && oz + 1 >= cz && oz <= cz + 1) continue;
          const CellSum& cs = cells_[oc];
          const double r[3] = {x[i] - cs.x, y[i] - cs.y, z[i] - cs.z};
          f.add(r, cs.a, bi, sigma2, stretch);
          f.add_dipole(r, cs.m, sigma2);
        }
      du[i] = {f.u[0], f.u[1], f.u[2]};
      da[i] = {f.s[0] + loc[0], f.s[1] + loc[1], f.s[2] + loc[2]};
    }
  }, 64);
}

void VortexSystem::velocities(VortexSum sum, std::vector<Vec3>& out) const {
  std::vector<Vec3> da(v_.size());
  out.resize(v_.size());
  rates(v_.p.x.data(), v_.p.y.data(), v_.p.z.data(), v_.ax.data(), v_.ay.data(), v_.az.data(), v_.temperature.data(), out,
        da, sum);
}

Vec3 VortexSystem::velocity_at(const Vec3& x) const {
  // Direct sum: a query point is not worth a grid.
  Influence f;
  const double sigma2 = s_.core * s_.core;
  for (std::size_t j = 0; j < v_.size(); ++j) {
    const double r[3] = {x[0] - v_.p.x[j], x[1] - v_.p.y[j], x[2] - v_.p.z[j]};
    const double aj[3] = {v_.ax[j], v_.ay[j], v_.az[j]};
    f.add(r, aj, aj, sigma2, false);
  }
  return {f.u[0], f.u[1], f.u[2]};
}

void VortexSystem::step() {
  const std::size_t n = v_.size();
  const double dt = s_.dt, h = 0.5 * dt;
  // Midpoint rule: rates at the start (u0_, a0_: kept from the last step's end), a half step,
  // rates there, the full step with those. Solids add their dipoles to the velocities.
  if (!solids_.empty()) set_dipoles(), add_solid_velocity(v_, u0_);
  for (std::size_t i = 0; i < n; ++i) {
    mid_.p.x[i] = v_.p.x[i] + h * u0_[i][0], mid_.p.y[i] = v_.p.y[i] + h * u0_[i][1], mid_.p.z[i] = v_.p.z[i] + h * u0_[i][2];
    mid_.ax[i] = v_.ax[i] + h * a0_[i][0], mid_.ay[i] = v_.ay[i] + h * a0_[i][1], mid_.az[i] = v_.az[i] + h * a0_[i][2];
  }
  rates(mid_.p.x.data(), mid_.p.y.data(), mid_.p.z.data(), mid_.ax.data(), mid_.ay.data(), mid_.az.data(),
        v_.temperature.data(), u1_, a1_, s_.sum);
  if (!solids_.empty()) add_solid_velocity(mid_, u1_);
  const double cool = std::exp(-s_.cooling * dt), ta = s_.ambient_temperature;
  for (std::size_t i = 0; i < n; ++i) {
    v_.p.x[i] += dt * u1_[i][0], v_.p.y[i] += dt * u1_[i][1], v_.p.z[i] += dt * u1_[i][2];
    v_.ax[i] += dt * a1_[i][0], v_.ay[i] += dt * a1_[i][1], v_.az[i] += dt * a1_[i][2];
    v_.temperature[i] = ta + (v_.temperature[i] - ta) * cool;
  }
  ++step_;
  time_ += dt;
  if (!solids_.empty()) keep_vortons_out();
  rates(v_.p.x.data(), v_.p.y.data(), v_.p.z.data(), v_.ax.data(), v_.ay.data(), v_.az.data(), v_.temperature.data(), u0_,
        a0_, s_.sum);
  if (passive_) {
    sample_field();
    passive_->step();
  }
  // (u0_ stays the vortons' own rates; the recorded velocities include the solids' dipoles)
  const Box& box = s_.domain.box;
  for (std::size_t i = 0; i < n; ++i) {
    v_.p.vx[i] = u0_[i][0], v_.p.vy[i] = u0_[i][1], v_.p.vz[i] = u0_[i][2];
    if (!solids_.empty()) {
      const Vec3 d = solid_velocity_at({v_.p.x[i], v_.p.y[i], v_.p.z[i]});
      v_.p.vx[i] += d[0], v_.p.vy[i] += d[1], v_.p.vz[i] += d[2];
    }
    const double p[3] = {v_.p.x[i], v_.p.y[i], v_.p.z[i]};
    for (int a = 0; a < 3; ++a)
      if (!(p[a] >= box.min[a] && p[a] <= box.max[a]))
        throw Error("step " + std::to_string(step_) + ": vorton " + std::to_string(v_.p.id[i]) +
                    (std::isfinite(p[a]) ? " left the domain" : " is not finite"));
  }
}

void VortexSystem::sample_field() {
  // The box around the vortons, the passive particles and the emitters, with a margin of a
  // few cores; velocity_cells along its longest side; the direct sum at every node.
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  auto grow = [&](double x, double y, double z) {
    const double p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  };
  for (std::size_t i = 0; i < v_.size(); ++i) grow(v_.p.x[i], v_.p.y[i], v_.p.z[i]);
  const ParticleSet& f = passive_->particles();
  for (std::size_t i = 0; i < f.size(); ++i) grow(f.x[i], f.y[i], f.z[i]);
  for (const Emitter& e : passive_->settings().emitters) {
    grow(e.position[0], e.position[1], e.position[2]);
    if (e.kind == EmitterKind::kBox) grow(e.box.min[0], e.box.min[1], e.box.min[2]), grow(e.box.max[0], e.box.max[1], e.box.max[2]);
  }
  const double margin = 4 * s_.core;
  double longest = 0;
  for (int a = 0; a < 3; ++a) lo[a] -= margin, hi[a] += margin, longest = std::max(longest, hi[a] - lo[a]);
  field_.spacing = longest / s_.velocity_cells;
  for (int a = 0; a < 3; ++a) {
    field_.origin[a] = lo[a];
    field_.nodes[a] = static_cast<std::size_t>(std::ceil((hi[a] - lo[a]) / field_.spacing)) + 1;
  }
  field_.u.resize(field_.nodes[0] * field_.nodes[1] * field_.nodes[2]);
  const std::size_t nx = field_.nodes[0], ny = field_.nodes[1];
  parallel_for(field_.u.size(), [&](std::size_t b, std::size_t e, int) {
    for (std::size_t k = b; k < e; ++k) {
      const Vec3 x{field_.origin[0] + double(k % nx) * field_.spacing, field_.origin[1] + double((k / nx) % ny) * field_.spacing,
                   field_.origin[2] + double(k / (nx * ny)) * field_.spacing};
      field_.u[k] = velocity_at(x);
      if (!solids_.empty()) {
        const Vec3 d = solid_velocity_at(x);
        for (int a = 0; a < 3; ++a) field_.u[k][a] += d[a];
      }
    }
  }, 16);
}

VortexSystem::State VortexSystem::state() const {
  State st{v_, step_, time_, {}};
  if (passive_) st.passive = passive_->state();
  return st;
}

Vec3 VortexSystem::total_strength() const {
  Vec3 t{0, 0, 0};
  for (std::size_t i = 0; i < v_.size(); ++i) t[0] += v_.ax[i], t[1] += v_.ay[i], t[2] += v_.az[i];
  return t;
}

void VortexSystem::restore(State st) {
  if (st.vortons.size() != v_.size())
    throw Error("the checkpoint holds " + std::to_string(st.vortons.size()) + " vortons, the scene " +
                std::to_string(v_.size()));
  st.vortons.p.check_finite("checkpoint");
  if (!all_finite(st.vortons.ax) || !all_finite(st.vortons.ay) || !all_finite(st.vortons.az) ||
      !all_finite(st.vortons.temperature) || !std::isfinite(st.time) || st.time < 0)
    throw Error("checkpoint: a vorton's strength, temperature or the time is not a finite number");
  v_ = std::move(st.vortons);
  step_ = st.step;
  time_ = st.time;
  if (passive_) passive_->restore(std::move(st.passive));
  rates(v_.p.x.data(), v_.p.y.data(), v_.p.z.data(), v_.ax.data(), v_.ay.data(), v_.az.data(), v_.temperature.data(), u0_,
        a0_, s_.sum);
}

std::size_t VortexSystem::memory_bytes() const {
  auto vortons = [](const Vortons& v) {
    return v.p.memory_bytes() + (v.ax.capacity() + v.ay.capacity() + v.az.capacity() + v.temperature.capacity()) * sizeof(double);
  };
  return vortons(v_) + vortons(mid_) + grid_.memory_bytes() + cells_.capacity() * sizeof(CellSum) +
         occupied_.capacity() * sizeof(std::uint32_t) +
         (u0_.capacity() + a0_.capacity() + u1_.capacity() + a1_.capacity() + field_.u.capacity()) * sizeof(Vec3) +
         (passive_ ? passive_->memory_bytes() : 0);
}

}  // namespace cascade::models
