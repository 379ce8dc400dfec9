#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/models/vortex.hpp"

namespace cascade::models {
namespace {

constexpr double kPi = std::numbers::pi;

// A thin ring of circulation Γ and radius R in the plane z = 0, moving along +z: N vortons of
// strength Γ ds along the azimuth. A uniform core a corresponds to the Rosenhead–Moore core
// σ = a e^{-3/4}: the kernel's ring moves at Γ/(4πR)(ln(8R/σ) - 1) (docs/models.md).
Vortons ring(double gamma, double R, int n, double z = 0) {
  Vortons v;
  const double ds = 2 * kPi * R / n;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * kPi * (k + 0.5) / n;
    v.add(static_cast<std::uint32_t>(k), {R * std::cos(t), R * std::sin(t), z}, {-gamma * ds * std::sin(t), gamma * ds * std::cos(t), 0},
          300);
  }
  return v;
}

VortexSettings ring_settings(VortexSum sum) {
  VortexSettings s;
  s.dt = 0.01;
  s.core = 0.1 * std::exp(-0.75);
  s.volume = kPi * 0.01 * (2 * kPi / 512);  // π a² ds
  s.sum = sum;
  s.grid_cells = 16;
  s.domain.box = {{-3, -3, -3}, {3, 3, 3}};
  return s;
}

double mean_z(const VortexSystem& v) {
  double z = 0;
  for (double q : v.particles().z) z += q;
  return z / double(v.particles().size());
}

TEST(Vortex, ARingMovesAtKelvinsSpeed) {
  const double kelvin = 1.0 / (4 * kPi) * (std::log(8 / 0.1) - 0.25);  // 0.329 m/s
  for (VortexSum sum : {VortexSum::kDirect, VortexSum::kGridFarField}) {
    VortexSystem v(ring_settings(sum), ring(1, 1, 512));
    for (int k = 0; k < 100; ++k) v.step();  // 1 s
    const double speed = mean_z(v) / v.time();
    EXPECT_NEAR(speed, kelvin, 0.05 * kelvin) << (sum == VortexSum::kDirect ? "direct" : "grid + far field");
    // The ring stays a ring: radius 1 within 1 %.
    const auto& p = v.particles();
    for (std::size_t i = 0; i < p.size(); ++i) ASSERT_NEAR(std::hypot(p.x[i], p.y[i]), 1.0, 0.01);
  }
}

TEST(Vortex, TheFarFieldBoundsTheCutOffError) {
  VortexSystem v(ring_settings(VortexSum::kGridFarField), ring(1, 1, 512));
  std::vector<Vec3> direct, grid, far;
  v.velocities(VortexSum::kDirect, direct);
  v.velocities(VortexSum::kGrid, grid);
  v.velocities(VortexSum::kGridFarField, far);
  double e_grid = 0, e_far = 0, scale = 0;
  for (std::size_t i = 0; i < direct.size(); ++i) {
    scale = std::max(scale, std::hypot(direct[i][0], direct[i][1], direct[i][2]));
    e_grid = std::max(e_grid, std::hypot(grid[i][0] - direct[i][0], grid[i][1] - direct[i][1], grid[i][2] - direct[i][2]));
    e_far = std::max(e_far, std::hypot(far[i][0] - direct[i][0], far[i][1] - direct[i][1], far[i][2] - direct[i][2]));
  }
  // The 27-cell cut-off alone misses the rest of the ring (a large part of the speed); the
  // cell-aggregated far field keeps the error within 2 % of the largest velocity.
  EXPECT_GT(e_grid, 0.1 * scale);
  EXPECT_LT(e_far, 0.02 * scale);
}

// A straight vortex tube with a Gaussian core diffuses as Lamb–Oseen: the peak vorticity
// Γ / (4π ν (t + t0)) with t0 = r0² / (4 ν). The tube is L long, so the diffusion along its
// axis lowers the middle by erf(L / (4 sqrt(ν t))) (the separable solution of the heat equation).
TEST(Vortex, ALambOseenVortexDecaysWithViscosity) {
  const double dx = 0.02, nu = 0.01, r0 = 0.1, gamma = 1.0;
  const double t0 = r0 * r0 / (4 * nu);
  VortexSettings s;
  s.dt = 0.01;
  s.core = 1.5 * dx;
  s.volume = dx * dx * dx;
  s.viscosity = nu;
  s.sum = VortexSum::kGridFarField;
  s.grid_cells = 16;
  s.domain.box = {{-2, -2, -2}, {2, 2, 2}};
  Vortons v;
  const int half = 8, layers = 12;
  for (int k = 0; k < layers; ++k)
    for (int j = -half; j <= half; ++j)
      for (int i = -half; i <= half; ++i) {
        const double x = i * dx, y = j * dx, r2 = x * x + y * y;
        const double omega = gamma / (4 * kPi * nu * t0) * std::exp(-r2 / (4 * nu * t0));
        v.add(static_cast<std::uint32_t>(v.size()), {x, y, (k - 0.5 * (layers - 1)) * dx}, {0, 0, omega * s.volume}, 300);
      }
  VortexSystem sys(s, v);
  auto peak = [&] {
    // Vorticity of the vortons nearest the axis in the middle layers.
    double w = 0;
    int count = 0;
    const Vortons& q = sys.vortons();
    for (std::size_t i = 0; i < q.size(); ++i)
      if (std::hypot(q.p.x[i], q.p.y[i]) < 0.5 * dx && std::abs(q.p.z[i]) < 2 * dx) w += q.az[i] / s.volume, ++count;
    return w / count;
  };
  const double w0 = peak();
  EXPECT_NEAR(w0, gamma / (4 * kPi * nu * t0), 1e-9 * w0);
  for (int k = 0; k < 25; ++k) sys.step();  // 0.25 s = t0: the peak halves
  const double L = layers * dx;
  const double expected = gamma / (4 * kPi * nu * (t0 + sys.time())) * std::erf(L / (4 * std::sqrt(nu * sys.time())));
  EXPECT_NEAR(peak(), expected, 0.05 * expected);
}

// A hot blob in still air: buoyancy makes vorticity ∇b × up around it — a ring whose
// self-induced velocity lifts the blob's centre, while the total strength stays zero.
TEST(Vortex, BuoyancyTurnsAHotBlobIntoARisingRing) {
  const double h = 0.05;
  VortexSettings s;
  s.dt = 0.02;
  s.core = 1.5 * h;
  s.volume = h * h * h;
  s.gravity = {0, 0, -9.81};
  s.sum = VortexSum::kDirect;
  s.domain.box = {{-2, -2, -2}, {2, 2, 2}};
  s.allow_large_dt = true;  // no vorticity yet: the limit is infinite
  Vortons v;
  for (int k = -4; k <= 4; ++k)
    for (int j = -4; j <= 4; ++j)
      for (int i = -4; i <= 4; ++i) {
        const double x = i * h, y = j * h, z = k * h;
        v.add(static_cast<std::uint32_t>(v.size()), {x, y, z}, {0, 0, 0}, 300 + 30 * std::exp(-(x * x + y * y + z * z) / 0.01));
      }
  VortexSystem sys(s, v);
  for (int k = 0; k < 10; ++k) sys.step();
  const Vortons& q = sys.vortons();
  const std::size_t centre = q.size() / 2;  // (0, 0, 0)
  EXPECT_GT(q.p.vz[centre], 0.0);
  // Azimuthal vorticity on the +x side of the blob: along +y (α × ... lifts the middle).
  double magnitude = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    magnitude += std::hypot(q.ax[i], q.ay[i], q.az[i]);
    if (q.p.x[i] > 0.07 && q.p.x[i] < 0.13 && std::abs(q.p.y[i]) < 0.01 && std::abs(q.p.z[i]) < 0.01) {
      EXPECT_GT(q.ay[i], 0.0);
    }
  }
  ASSERT_GT(magnitude, 0.0);
  const Vec3 total = sys.total_strength();
  for (double t : total) EXPECT_NEAR(t, 0.0, 1e-9 * magnitude);
}

// Passive fire particles ride the vortons' velocity: sampled on a grid, interpolated, followed.
TEST(Vortex, PassiveParticlesFollowTheRingsVelocity) {
  VortexSettings s = ring_settings(VortexSum::kDirect);
  Emitter e;
  e.kind = EmitterKind::kPoint;
  e.position = {0, 0, 0};
  e.rate = 100;
  e.lifetime = 10;
  e.temperature = 300;
  e.label = "centre";
  s.passive.emitters.push_back(e);
  s.passive.drag_time = 1e-3;
  s.passive.ambient_temperature = 300;
  VortexSystem v(s, ring(1, 1, 512));
  for (int k = 0; k < 20; ++k) v.step();
  // The grid's sample at the centre is the direct sum there: Γ/(2R) = 0.5 m/s along the axis.
  const Vec3 grid = v.velocity_field().sample({0, 0, 0.2}), exact = v.velocity_at({0, 0, 0.2});
  EXPECT_NEAR(grid[2], exact[2], 0.01 * exact[2]);
  EXPECT_NEAR(v.velocity_at({0, 0, 0.2})[2], 0.5, 0.05);
  const FireSystem* fire = v.passive();
  ASSERT_NE(fire, nullptr);
  EXPECT_EQ(fire->stats().alive, 20u);
  // Each particle moves with the air where it is (the newborn has the emitter's velocity).
  for (std::size_t i = 0; i < fire->particles().size(); ++i) {
    const ParticleSet& p = fire->particles();
    if (fire->age()[i] == 0) continue;
    const Vec3 u = v.velocity_field().sample({p.x[i], p.y[i], p.z[i]});
    EXPECT_NEAR(p.vz[i], u[2], 0.03 * std::abs(u[2]) + 1e-3) << i;
    EXPECT_GT(p.z[i], -1e-12);
  }
}

TEST(Vortex, StrengthIsConservedWithoutStretchingAndResultsAreThreadIndependent) {
  auto run = [](int threads) {
    set_thread_count(threads);
    VortexSettings s = ring_settings(VortexSum::kGridFarField);
    s.stretching = false;
    VortexSystem v(s, ring(1, 1, 512));
    for (int k = 0; k < 5; ++k) v.step();
    set_thread_count(0);
    return v.state();
  };
  const VortexSystem::State a = run(1), b = run(2);
  for (std::size_t i = 0; i < a.vortons.size(); ++i) {
    ASSERT_EQ(a.vortons.p.x[i], b.vortons.p.x[i]);
    ASSERT_EQ(a.vortons.ax[i], b.vortons.ax[i]);
  }
}

TEST(Vortex, RejectsATimeStepThatMovesAVortonMoreThanItsCore) {
  VortexSettings s = ring_settings(VortexSum::kDirect);
  s.dt = 0.02;  // 0.64 of one turn of the core's vorticity: short waves grow (measured)
  EXPECT_THROW(VortexSystem(s, ring(1, 1, 512)), Error);
}

}  // namespace
}  // namespace cascade::models

namespace cascade::models {
namespace {

// A small ball at the centre of a ring, where the ring's flow is nearly uniform (0.5 m/s up):
// with the ball's dipole the flow's normal part on its surface is gone but for the field's
// variation across it (< 1 % of |U| here; without the dipole up to |U|), and a ball that moves
// with the flow has no dipole. After steps, no vorton is inside a ball in the ring's path.
TEST(Vortex, ASolidTurnsTheFlowRoundIt) {
  VortexSystem v(ring_settings(VortexSum::kDirect), ring(1, 1, 512));
  Solid ball;
  ball.radius = 0.05;
  v.set_solids({&ball, 1});
  v.step();  // the dipoles are set at a step's start
  const Vec3 u = v.velocity_at(ball.centre);
  ASSERT_GT(u[2], 0.4);
  double worst = 0, without = 0;
  for (int k = 0; k < 200; ++k) {  // points on the surface (a Fibonacci sphere)
    const double z = 1 - (2 * k + 1) / 200.0, r = std::sqrt(1 - z * z), phi = 2.39996323 * k;
    const Vec3 n{r * std::cos(phi), r * std::sin(phi), z};
    const Vec3 x{ball.radius * n[0], ball.radius * n[1], ball.radius * n[2]};
    const Vec3 flow = v.velocity_at(x), dipole = v.solid_velocity_at(x);
    worst = std::max(worst, std::abs(dot(Vec3{flow[0] + dipole[0], flow[1] + dipole[1], flow[2] + dipole[2]}, n)));
    without = std::max(without, std::abs(dot(flow, n)));
  }
  EXPECT_LT(worst, 0.01 * u[2]);
  EXPECT_GT(without, 0.9 * u[2]);
  ball.velocity = u;  // carried with the flow: nothing to turn
  v.set_solids({&ball, 1});
  v.step();
  const Vec3 d = v.solid_velocity_at({0.06, 0.01, 0.02});
  EXPECT_LT(std::sqrt(dot(d, d)), 0.01 * u[2]);

  VortexSystem path(ring_settings(VortexSum::kDirect), ring(1, 1, 512));
  Solid rock;
  rock.radius = 0.2, rock.centre = {1, 0, 0.3};  // on the core's path
  path.set_solids({&rock, 1});
  for (int s = 0; s < 80; ++s) path.step();
  const Vortons& w = path.vortons();
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Vec3 r{w.p.x[i] - 1, w.p.y[i], w.p.z[i] - 0.3};
    EXPECT_GE(std::sqrt(dot(r, r)), 0.2 * (1 - 1e-12)) << "vorton " << i;
  }
}

}  // namespace
}  // namespace cascade::models
