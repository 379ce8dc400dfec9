// Insertion and outlets (dem/particle_flow.hpp): a sieve curve holds by mass, an insert keeps
// its rate (by number and by mass) without overlap and the same for a seed, an outlet counts
// per material, and a DemSystem takes particles in and out between steps — refusing a reused
// id and staying as it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/particle_flow.hpp"

namespace cascade {
namespace {

Material glass(const char* name = "glass", double density = 2500) {
  Material m;
  m.name = name;
  m.density = density;
  m.youngs_modulus = 5e7;
  m.poisson_ratio = 0.25;
  m.restitution = 0.5;
  m.friction = 0.5;
  return m;
}

TEST(ParticleFlow, ASieveCurveHoldsByMass) {
  RadiusDef r;
  r.psd = {{0.001, 0.0}, {0.002, 0.3}, {0.004, 1.0}};
  validate_psd(r.psd);
  Random rng(3);
  double below = 0, total = 0;
  for (int k = 0; k < 200000; ++k) {
    const double x = draw_radius(r, rng);
    ASSERT_GE(x, 0.0005);
    ASSERT_LE(x, 0.002);
    const double m = x * x * x;
    total += m;
    if (2 * x <= 0.002) below += m;
  }
  EXPECT_NEAR(below / total, 0.3, 0.01);
  EXPECT_THROW(validate_psd({{0.002, 0.0}, {0.001, 1.0}}), GenerateError);
  EXPECT_THROW(validate_psd({{0.001, 0.0}, {0.002, 0.9}}), GenerateError);
}

// Particles accumulated from a flow's batches (no motion), as a run would hold them.
struct Accumulated {
  Particles p;
  void apply(const FlowChanges& c) {
    std::vector<std::uint32_t> gone = c.removed;
    std::sort(gone.begin(), gone.end());
    Particles kept;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!std::binary_search(gone.begin(), gone.end(), p.id[i])) kept.append(p, i);
    for (std::size_t i = 0; i < c.added.size(); ++i) kept.append(c.added, i);
    p = std::move(kept);
  }
};

InsertDef box_insert(double rate, double mass_rate) {
  InsertDef d;
  d.name = "feed";
  d.region.box = {{0, 0, 0}, {0.05, 0.05, 0.05}};
  d.radius = {0.001, 0.002, false, {}};
  d.rate = rate, d.mass_rate = mass_rate;
  d.every = 50;
  d.velocity = {0, 0, -1};
  d.velocity_spread = 0.1;
  d.seed = 9;
  return d;
}

TEST(ParticleFlow, AnInsertKeepsItsRateWithoutOverlapAndTheSameForASeed) {
  const double dt = 1e-4;
  auto run = [&](std::uint64_t steps) {
    ParticleFlow flow({box_insert(2000, 0)}, {}, {glass()}, {}, dt, 10);
    Accumulated a;
    for (std::uint64_t s = 0; s <= steps; ++s)
      if (flow.due(s)) a.apply(flow.changes(a.p, s, double(s) * dt));
    return a.p;
  };
  const Particles p = run(2500);  // t = 0.25 s: 500 particles
  ASSERT_EQ(p.size(), 500u);
  EXPECT_EQ(p.id.front(), 10u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GE(p.x[i] - p.radius[i], 0.0);
    EXPECT_LE(p.z[i] + p.radius[i], 0.05);
    EXPECT_NEAR(p.vz[i], -1.0, 0.1 + 1e-12);
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      ASSERT_GE(std::sqrt(dx * dx + dy * dy + dz * dz), p.radius[i] + p.radius[j]) << i << " and " << j << " overlap";
    }
  }
  const Particles again = run(2500);
  EXPECT_EQ(p.x, again.x);
  EXPECT_EQ(p.radius, again.radius);
}

// Insertion in front of a mesh face (an inlet): a square tilted 30 degrees about x, particles
// swept along its normal. Every particle lies in the layer (its centre over the square,
// r to length − r in front of it), none overlap, the rate holds, and the face is covered
// evenly by area: each of its two triangles gets its share.
TEST(ParticleFlow, AFaceInsertFillsTheLayerInFrontOfItEvenly) {
  const double c = std::cos(std::numbers::pi / 6), sn = std::sin(std::numbers::pi / 6);
  auto on_square = [&](double u, double v) { return Vec3{u, c * v, sn * v}; };  // (u, v) in the tilted plane
  const Vec3 normal{0, -sn, c};
  InsertDef d = box_insert(4000, 0);
  SweptFace f;
  // Two triangles in the plane, one twice the other's area: (0,0) (0.06,0) (0.06,0.06) below
  // the diagonal, (0,0) (0.06,0.06) (0,0.03) above it.
  f.triangles = {{on_square(0, 0), on_square(0.06, 0), on_square(0.06, 0.06)},
                 {on_square(0, 0), on_square(0.06, 0.06), on_square(0, 0.03)}};
  f.direction = normal;
  f.length = 0.02;
  d.region.face = f;
  ParticleFlow flow({d}, {}, {glass()}, {}, 1e-4, 0);
  Accumulated a;
  for (std::uint64_t s = 0; s <= 1500; ++s)
    if (flow.due(s)) a.apply(flow.changes(a.p, s, double(s) * 1e-4));
  const Particles& p = a.p;
  ASSERT_EQ(p.size(), 600u);  // 4000/s for 0.15 s
  int lower = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x{p.x[i], p.y[i], p.z[i]};
    const double h = dot(x, normal);  // height over the face's plane (through the origin)
    const double v = (x[1] - h * normal[1]) / c, u = x[0];
    EXPECT_GE(h, p.radius[i] - 1e-12);
    EXPECT_LE(h, 0.02 - p.radius[i] + 1e-12);
    const bool below = v <= u + 1e-12 && v >= -1e-12 && u <= 0.06 + 1e-12;
    const bool above = v >= u - 1e-12 && u >= -1e-12 && v <= 0.03 + 0.5 * u + 1e-12;
    EXPECT_TRUE(below || above) << "particle " << i << " is not over the face: u " << u << ", v " << v;
    if (v < u) ++lower;
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      ASSERT_GE(std::sqrt(dx * dx + dy * dy + dz * dz), p.radius[i] + p.radius[j]) << i << " and " << j << " overlap";
    }
  }
  EXPECT_NEAR(lower, 400, 40) << "two thirds of the face's area, two thirds of the particles (3.5 sigma)";
  InsertDef thin = d;
  thin.region.face->length = 0.003;  // thinner than the largest sphere
  EXPECT_THROW(ParticleFlow({thin}, {}, {glass()}, {}, 1e-4, 0), Error);
}

// A plane wall keeps inserted particles on its side while it is in, not once it is out.
TEST(ParticleFlow, InsertedParticlesStayOnThePlanesThatAreIn) {
  const Wall divider{{0, 0, 0.025}, {0, 0, 1}, -1, "divider"};
  for (std::uint8_t in : {std::uint8_t{1}, std::uint8_t{0}}) {
    ParticleFlow flow({box_insert(2000, 0)}, {}, {glass()}, {divider}, 1e-4, 0);
    const std::uint8_t active[] = {in};
    const FlowChanges c = flow.changes(Particles{}, 1000, 0.1, active);
    ASSERT_GT(c.added.size(), 50u);
    double lowest = 1;
    for (std::size_t i = 0; i < c.added.size(); ++i) lowest = std::min(lowest, c.added.z[i] - c.added.radius[i]);
    if (in) {
      EXPECT_GE(lowest, 0.025) << "above the divider";
    } else {
      EXPECT_LT(lowest, 0.025) << "the divider is out";
    }
  }
}

TEST(ParticleFlow, AMassRateIsKeptToWithinOneParticle) {
  const double dt = 1e-4, rate = 0.02;  // 20 g/s
  ParticleFlow flow({box_insert(0, rate)}, {}, {glass()}, {}, dt, 0);
  Accumulated a;
  for (std::uint64_t s = 0; s <= 3000; ++s)
    if (flow.due(s)) a.apply(flow.changes(a.p, s, double(s) * dt));
  double mass = 0;
  for (std::size_t i = 0; i < a.p.size(); ++i) mass += 1.0 / a.p.inv_mass[i];
  const double biggest = 2500 * 4.0 / 3.0 * std::numbers::pi * 8e-9;
  EXPECT_GE(mass, rate * 0.3 - 1e-12);
  EXPECT_LE(mass, rate * 0.3 + biggest);
  EXPECT_EQ(flow.state().inserted_mass[0], mass);
}

TEST(ParticleFlow, AnOutletCountsWhatLeavesPerMaterial) {
  RemoveDef out;
  out.name = "outlet";
  out.region.box = {{-1, -1, -1}, {1, 1, 0}};
  ParticleFlow flow({}, {out}, {glass(), glass("steel", 7800)}, {}, 1e-4, 0);
  Particles p;
  const Material g = glass(), s = glass("steel", 7800);
  p.add(0, 0.01, g, 0, {0, 0, -0.5}, {}, {});
  p.add(1, 0.01, s, 1, {0, 0, -0.2}, {}, {});
  p.add(2, 0.01, g, 0, {0, 0, 0.5}, {}, {});
  const FlowChanges c = flow.changes(p, 0, 0.0);
  EXPECT_EQ(c.removed, (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(flow.state().removed, (std::vector<std::uint64_t>{1, 1}));
  EXPECT_DOUBLE_EQ(flow.state().removed_mass[1], 1.0 / p.inv_mass[1]);
  std::vector<double> v;
  flow.values(v);
  EXPECT_EQ(flow.columns(), (std::vector<std::string>{"outlet_count", "outlet_mass", "outlet_mass_glass", "outlet_mass_steel"}));
  EXPECT_EQ(v[0], 2.0);
  FlowState wrong;
  EXPECT_THROW(flow.restore(wrong), Error);
}

// A refill insert brings back as many particles as its outlet took (a silo kept at constant
// fill): none before the outlet takes any, then the outlet's count at each batch.
TEST(ParticleFlow, ARefillInsertReplacesWhatItsOutletTook) {
  RemoveDef out;
  out.name = "outlet";
  out.region.box = {{0, 0, -0.1}, {0.05, 0.05, 0}};
  InsertDef back = box_insert(0, 0);
  back.name = "refill";
  back.refill = 0;
  back.every = 10;
  ParticleFlow flow({back}, {out}, {glass()}, {}, 1e-4, 100);
  Particles p;
  for (std::uint32_t k = 0; k < 7; ++k) p.add(k, 0.001, glass(), 0, {0.005 + 0.005 * k, 0.02, -0.05}, {}, {});
  const FlowChanges nothing = flow.changes(Particles{}, 10, 0.001);
  EXPECT_EQ(nothing.added.size(), 0u) << "the outlet has taken nothing";
  const FlowChanges c = flow.changes(p, 20, 0.002);
  EXPECT_EQ(c.removed.size(), 7u);
  EXPECT_EQ(c.added.size(), 7u) << "the seven that left come back in the region";
  for (std::size_t i = 0; i < c.added.size(); ++i) EXPECT_GE(c.added.z[i], 0.0);
  EXPECT_EQ(flow.state().inserted[0], 7u);
  EXPECT_EQ(flow.changes(Particles{}, 30, 0.003).added.size(), 0u) << "and no more";
  InsertDef both = back;
  both.rate = 10;
  EXPECT_THROW(ParticleFlow({both}, {out}, {glass()}, {}, 1e-4, 0), Error);
  InsertDef dangling = back;
  dangling.refill = 3;
  EXPECT_THROW(ParticleFlow({dangling}, {out}, {glass()}, {}, 1e-4, 0), Error);
}

DemSettings box_settings() {
  DemSettings s;
  s.dt = 1e-5;
  s.gravity = {0, 0, -9.81};
  s.materials = {glass()};
  s.domain = {{0, 0, 0}, {0.05, 0.05, 0.1}};
  s.walls = box_walls(s.domain, -1, "box");
  return s;
}

// Two rows of ten beads (ids 0-9 below, 10-19 above), each upper one over a lower one.
Particles two_rows_of_beads() {
  Particles start;
  const Material g = glass();
  for (std::uint32_t i = 0; i < 20; ++i)
    start.add(i, 0.002, g, 0, {0.005 + 0.0045 * (i % 10), 0.025, 0.0021 + 0.005 * (i / 10)}, {}, {});
  return start;
}

TEST(ParticleFlow, ADemSystemTakesParticlesInAndOutBetweenSteps) {
  const Particles start = two_rows_of_beads();
  const Material g = glass();
  DemSystem sys(box_settings(), start);
  for (int k = 0; k < 2000; ++k) sys.step();
  // A reused id is refused and changes nothing: the run continues as its twin's.
  DemSystem twin = sys;
  Particles bad;
  bad.add(3, 0.002, g, 0, {0.025, 0.025, 0.08}, {}, {});
  EXPECT_THROW(sys.add_particles(bad), Error);
  for (int k = 0; k < 100; ++k) sys.step(), twin.step();
  EXPECT_EQ(sys.state().particles.x, twin.state().particles.x);
  // In: two more, dropped onto the lower row; out: the upper row.
  Particles more;
  more.add(100, 0.002, g, 0, {0.02, 0.025, 0.012}, {}, {});
  more.add(101, 0.0025, g, 0, {0.03, 0.025, 0.012}, {}, {});
  sys.add_particles(more);
  EXPECT_EQ(sys.particles().size(), 22u);
  const std::vector<std::uint32_t> upper{10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 999};
  sys.remove_particles(upper);
  EXPECT_EQ(sys.particles().size(), 12u);
  for (std::uint32_t id : sys.particles().id) EXPECT_TRUE(id < 10 || id >= 100) << id;
  for (int k = 0; k < 10000; ++k) sys.step();
  const DemSystem::State st = sys.state();
  ASSERT_EQ(st.particles.size(), 12u);
  // The newcomers landed on the lower row: every particle rests above the floor.
  for (std::size_t i = 0; i < st.particles.size(); ++i) EXPECT_LT(st.particles.z[i], 0.0095) << st.particles.id[i];
  // A state with other particles than at the start restores (resume of a run with insertion).
  DemSystem other(box_settings(), start);
  other.restore(st);
  sys.step(), other.step();
  EXPECT_EQ(sys.state().particles.x, other.state().particles.x);
}

TEST(ParticleFlow, APlacedParticleKeepsItsMotionAndLosesItsSprings) {
  // Two rows of beads on a floor, the upper one pushed sideways: sliding contacts with springs.
  const Particles start = two_rows_of_beads();
  DemSystem sys(box_settings(), start);
  sys.advance(8000);  // the upper row has landed on the lower one and stopped bouncing
  std::vector<std::uint32_t> upper;
  std::vector<double> push;
  for (std::uint32_t i = 10; i < 20; ++i) upper.push_back(i), push.insert(push.end(), {0.02, 0, 0});
  sys.set_velocities(upper, push);
  for (int k = 0; k < 20; ++k) sys.step();
  auto springs_of = [](const DemSystem::State& st, std::uint32_t id) {
    double most = 0, others = 0;  // the largest spring of id's contacts, and of everyone else's
    for (std::size_t i = 0; i < st.particles.size(); ++i)
      for (std::uint32_t k = st.nbr_begin[i]; k < st.nbr_begin[i + 1]; ++k) {
        const double v = std::abs(st.xi[3 * k]) + std::abs(st.xi[3 * k + 1]) + std::abs(st.xi[3 * k + 2]);
        double& into = st.particles.id[i] == id || st.nbr[k] == id ? most : others;
        into = std::max(into, v);
      }
    return std::pair{most, others};
  };
  const DemSystem::State before = sys.state();
  ASSERT_GT(springs_of(before, 12).first, 0.0);
  // Placed where it is: the same motion, no springs (others keep theirs); refusals change nothing.
  const Particles& p = sys.particles();
  const auto slot = static_cast<std::size_t>(std::find(p.id.begin(), p.id.end(), 12u) - p.id.begin());
  const double at[3] = {p.x[slot], p.y[slot], p.z[slot]};
  const double v[3] = {p.vx[slot], p.vy[slot], p.wz[slot]};
  const std::uint32_t twelve[1] = {12};
  EXPECT_THROW(sys.set_positions(twelve, std::vector<double>{0.01, 0.025, -0.001}), Error);  // below the floor
  EXPECT_EQ(sys.state().xi, before.xi);
  sys.set_positions(twelve, at);
  const DemSystem::State after = sys.state();
  EXPECT_EQ(springs_of(after, 12).first, 0.0);
  EXPECT_EQ(springs_of(after, 12).second, springs_of(before, 12).second);
  const Particles& q = sys.particles();
  const auto now = static_cast<std::size_t>(std::find(q.id.begin(), q.id.end(), 12u) - q.id.begin());
  EXPECT_TRUE(q.x[now] == at[0] && q.y[now] == at[1] && q.z[now] == at[2]);
  EXPECT_TRUE(q.vx[now] == v[0] && q.vy[now] == v[1] && q.wz[now] == v[2]);
  sys.step();  // and it runs on, touching its neighbours again
  EXPECT_GT(springs_of(sys.state(), 12).first, 0.0);
}

TEST(ParticleFlow, ArraysThatGrowthReplacesStayReadableWhileRetained) {
  // What a NumPy view taken before an insertion reads (the Python module retains while views
  // live): under AddressSanitizer a read of freed storage would fail this test.
  Particles start;
  const Material g = glass();
  for (std::uint32_t i = 0; i < 4; ++i) start.add(i, 0.002, g, 0, {0.005 + 0.01 * i, 0.025, 0.01}, {}, {});
  DemSystem sys(box_settings(), start);
  sys.retain_replaced_storage(true);
  const double* x = sys.particles().x.data();
  const std::uint32_t* id = sys.particles().id.data();
  const double x0 = x[0];
  const std::uint32_t id0 = id[0];
  Particles more;
  for (std::uint32_t i = 0; i < 40; ++i) more.add(100 + i, 0.002, g, 0, {0.005 + 0.0045 * (i % 10), 0.01 + 0.01 * (i / 10), 0.05}, {}, {});
  sys.add_particles(more);
  ASSERT_NE(sys.particles().x.data(), x);  // replaced by larger arrays
  EXPECT_EQ(x[0], x0);
  EXPECT_EQ(id[0], id0);
  sys.step();
  EXPECT_EQ(x[0], x0);  // (kept as it was, not updated)
  sys.retain_replaced_storage(false);  // given back now
  EXPECT_EQ(sys.particles().size(), 44u);
}

}  // namespace
}  // namespace cascade
