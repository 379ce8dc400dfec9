// The domain decomposition against one process: run under mpirun -np 2 and -np 4 (ctest does).
// Every process also runs the whole scene alone, so the reference is at hand everywhere.
#include <mpi.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/io/coarse_grain.hpp"
#include "cascade/io/contact_output.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/parallel/processes.hpp"
#include "dem_bench.hpp"

namespace cascade {
namespace {

int rank() { return process_rank(); }

// Owned ids of every process: none lost, none twice (the debug check of every step).
void expect_each_particle_owned_once(const DemSystem& sys, std::size_t total, std::uint64_t step) {
  const Particles& p = sys.particles();
  std::vector<unsigned> mine(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(sys.owned_count()));
  int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(process_count())), displs(counts.size());
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int sum = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) displs[r] = sum, sum += counts[r];
  std::vector<unsigned> all(static_cast<std::size_t>(sum));
  MPI_Allgatherv(mine.data(), count, MPI_UNSIGNED, all.data(), counts.data(), displs.data(), MPI_UNSIGNED, MPI_COMM_WORLD);
  std::sort(all.begin(), all.end());
  ASSERT_EQ(all.size(), total) << "step " << step;
  for (std::size_t i = 0; i < total; ++i) ASSERT_EQ(all[i], i) << "step " << step << ": id lost or duplicated";
}

// The positions, velocities, spins, forces and torques of the owned particles equal the
// reference's bit for bit.
void expect_same_owned_state(const DemSystem& sys, const DemSystem& ref, std::uint64_t step) {
  const Particles& p = sys.particles();
  const Particles& q = ref.particles();
  std::map<std::uint32_t, std::size_t> slot;
  for (std::size_t i = 0; i < q.size(); ++i) slot[q.id[i]] = i;
  for (std::size_t i = 0; i < sys.owned_count(); ++i) {
    const std::size_t j = slot.at(p.id[i]);
    const double a[15] = {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i], p.fx[i], p.fy[i], p.fz[i], p.tx[i], p.ty[i], p.tz[i]};
    const double b[15] = {q.x[j], q.y[j], q.z[j], q.vx[j], q.vy[j], q.vz[j], q.wx[j], q.wy[j], q.wz[j], q.fx[j], q.fy[j], q.fz[j], q.tx[j], q.ty[j], q.tz[j]};
    ASSERT_EQ(std::memcmp(a, b, sizeof a), 0) << "process " << rank() << ", step " << step << ": particle " << p.id[i]
                                              << " differs (x " << a[0] << " vs " << b[0] << ", fx " << a[9] << " vs " << b[9] << ")";
  }
}

void run_side_by_side(const Scene& scene, std::uint64_t steps, const DecompositionSettings& split) {
  DemSystem ref(scene.settings, scene.particles);
  std::unique_ptr<Halo> halo = make_halo(scene.settings, split);
  ASSERT_TRUE(halo);
  DemSystem sys(scene.settings, scene.particles, halo.get());
  const std::size_t n = scene.particles.size();
  for (std::uint64_t s = 1; s <= steps; ++s) {
    ref.step();
    sys.step();
    expect_each_particle_owned_once(sys, n, s);
    expect_same_owned_state(sys, ref, s);
    if (::testing::Test::HasFatalFailure()) return;
  }
  // The gathered state is the one process's state, file for file.
  const DemSystem::State a = sys.state(), b = ref.state();
  if (rank() == 0) {
    ASSERT_EQ(a.particles.size(), b.particles.size());
    EXPECT_TRUE(std::equal(a.xi.begin(), a.xi.end(), b.xi.begin(), b.xi.end()));
    EXPECT_TRUE(std::equal(a.particles.vx.begin(), a.particles.vx.end(), b.particles.vx.begin()));
    EXPECT_EQ(a.nbr, b.nbr);
  }
}

TEST(Mpi, TheSettlingPileIsTheSameBitForBitAsOnOneProcess) {
  Scene scene = load_scene(std::string(CASCADE_SCENES) + "/settling_pile.toml");
  run_side_by_side(scene, 3000, {});
}

TEST(Mpi, TheMultilevelBroadPhaseGivesTheSameStateOnSeveralProcesses) {
  Scene scene = load_scene(std::string(CASCADE_SCENES) + "/settling_pile.toml");
  scene.settings.broadphase = BroadPhase::kMultilevel;
  scene.settings.level_ratio = 1.2;
  run_side_by_side(scene, 1500, {});
}

Material soft_glass() {
  Material m;
  m.name = "soft glass";
  m.density = 2500;
  m.youngs_modulus = 5e6;
  m.poisson_ratio = 0.3;
  m.restitution = 0.7;
  m.friction = 0.4;
  m.rolling_friction = 0.01;
  return m;
}

// A fully periodic box of spheres in a sinusoidal shear wave, v_x = 0.5 sin(2 pi z / L): they
// collide, cross the periodic faces and the process boundaries. Radius `r` past half the lattice
// spacing (1.025 mm): a jammed box, every sphere touching its neighbours and their images.
Scene periodic_shear(double r = 1e-3) {
  Scene scene;
  DemSettings& s = scene.settings;
  s.dt = 2e-5;
  s.materials = {soft_glass()};
  const double spacing = 2.05e-3;
  const int k = 8;
  const double length = k * spacing;
  s.domain.min = {0, 0, 0};
  s.domain.max = {length, length, length};
  s.periodic = {true, true, true};
  std::uint32_t id = 0;
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b)
      for (int c = 0; c < k; ++c) {
        const double z = (c + 0.5) * spacing;
        const double jitter = 1e-5 * ((id * 7919) % 13 - 6.0);
        scene.particles.add(id++, r, s.materials[0], 0, {(a + 0.5) * spacing + jitter, (b + 0.5) * spacing, z},
                            {0.5 * std::sin(2 * M_PI * z / length), 0.05 * std::cos(7.0 * id), 0.0}, {0, 0, 0});
      }
  return scene;
}

TEST(Mpi, PeriodicShearIsTheSameBitForBitAsOnOneProcess) { run_side_by_side(periodic_shear(), 2000, {}); }

// The particles' stress and the coarse-grained fields each process computes from its own
// particles and contacts (and, for the fields, those of the others within the kernel's reach)
// are the bits one process computes from the whole state: particle by particle, point by point,
// every point of the grid in some piece.
void expect_analysis_in_pieces_as_one_process(const Scene& scene, std::uint64_t steps, const CoarseGrainSettings& cg,
                                              const DecompositionSettings& split = {}) {
  DemSystem ref(scene.settings, scene.particles);
  std::unique_ptr<Halo> halo = make_halo(scene.settings, split);
  DemSystem sys(scene.settings, scene.particles, halo.get());
  for (std::uint64_t s = 0; s < steps; ++s) ref.step(), sys.step();
  sys.refresh_ghosts();
  const PeriodicAxes periodic = PeriodicAxes::of(scene.settings);
  const DemSystem::State whole = ref.state();
  const std::vector<DemSystem::ContactRecord> all = ref.contact_records();

  const ContactFields one = contact_fields(whole, all, periodic);
  const DemSystem::State mine = sys.owned_particles();
  const ContactFields part = contact_fields(mine, sys.owned_particle_contacts(), periodic);
  double touching = 0;
  for (std::size_t q = 0; q < mine.particles.size(); ++q) {
    const auto at = std::lower_bound(whole.particles.id.begin(), whole.particles.id.end(), mine.particles.id[q]);
    ASSERT_TRUE(at != whole.particles.id.end() && *at == mine.particles.id[q]);
    const auto j = static_cast<std::size_t>(at - whole.particles.id.begin());
    ASSERT_EQ(part.coordination[q], one.coordination[j]) << "particle " << mine.particles.id[q];
    ASSERT_EQ(std::memcmp(part.stress[q].data(), one.stress[j].data(), sizeof(double) * 9), 0)
        << "process " << rank() << ": particle " << mine.particles.id[q] << "'s stress differs";
    touching += part.coordination[q] > 0;
  }
  double counts[1] = {touching};
  halo->sum(counts);
  EXPECT_GT(counts[0], 0.2 * double(whole.particles.size())) << "too few contacts for the check to check: " << counts[0];

  const CoarseGrainedFields g = coarse_grain(whole, all, scene.settings.domain, cg, periodic);
  const CoarseGrainedFields piece = coarse_grain_piece(sys, *halo, mine, sys.local_contact_records(), scene.settings.domain, cg);
  ASSERT_EQ(piece.whole, g.whole);
  std::vector<int> covered(g.density.size(), 0);
  int stressed = 0;
  for (std::size_t k = 0; k < piece.dims[2]; ++k)
    for (std::size_t j = 0; j < piece.dims[1]; ++j)
      for (std::size_t i = 0; i < piece.dims[0]; ++i) {
        const std::size_t here = i + piece.dims[0] * (j + piece.dims[1] * k);
        const std::size_t there = (piece.first[0] + i) + g.dims[0] * ((piece.first[1] + j) + g.dims[1] * (piece.first[2] + k));
        covered[there] = 1;
        const bool same = std::memcmp(&piece.density[here], &g.density[there], sizeof(double)) == 0 &&
                          std::memcmp(&piece.velocity[3 * here], &g.velocity[3 * there], 3 * sizeof(double)) == 0 &&
                          std::memcmp(&piece.kinetic_stress[9 * here], &g.kinetic_stress[9 * there], 9 * sizeof(double)) == 0 &&
                          std::memcmp(&piece.contact_stress[9 * here], &g.contact_stress[9 * there], 9 * sizeof(double)) == 0;
        ASSERT_TRUE(same) << "process " << rank() << ": grid point (" << piece.first[0] + i << ", " << piece.first[1] + j
                          << ", " << piece.first[2] + k << ") differs: density " << piece.density[here] << " vs "
                          << g.density[there];
        stressed += piece.contact_stress[9 * here] != 0.0;
      }
  MPI_Allreduce(MPI_IN_PLACE, covered.data(), static_cast<int>(covered.size()), MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  EXPECT_EQ(std::count(covered.begin(), covered.end(), 0), 0) << "grid points in no piece";
  MPI_Allreduce(MPI_IN_PLACE, &stressed, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_GT(stressed, 0) << "no contact stress on the grid: the check would not check";
}

TEST(Mpi, StressAndFieldsInPiecesAreTheOneProcessBits) {
  Scene pile = load_scene(std::string(CASCADE_SCENES) + "/settling_pile.toml");
  expect_analysis_in_pieces_as_one_process(pile, 12000, {0.004, 0.003});
}

TEST(Mpi, FieldsOnACoarseGridLeaveSomeProcessesWithoutPoints) {
  // Points at z = 0 and 45 mm, sub-domains 80 / n mm high: on 4 processes two hold none.
  Scene pile = load_scene(std::string(CASCADE_SCENES) + "/settling_pile.toml");
  DecompositionSettings split;
  split.ranks = {1, 1, process_count()};
  expect_analysis_in_pieces_as_one_process(pile, 12000, {0.045, 0.01}, split);
}

TEST(Mpi, StressAndFieldsInPiecesAreTheOneProcessBitsAcrossPeriodicFaces) {
  // A kernel reaching past the neighbouring sub-domains (3 w = 9 mm, boxes of 8 mm).
  expect_analysis_in_pieces_as_one_process(periodic_shear(1.04e-3), 400, {0.002, 0.003});
}

TEST(Mpi, ASlidingContactKeepsItsSpringAcrossAProcessBoundary) {
  // Sphere A rests on sphere B, B on the floor; both move along +x and A spins, so both
  // contacts slide with set springs while the pair crosses the boundary at x = 10 mm.
  Scene scene;
  DemSettings& s = scene.settings;
  s.dt = 1e-6;
  s.gravity = {0, 0, -9.81};
  s.materials = {soft_glass()};
  s.domain.min = {0, 0, 0};
  s.domain.max = {0.02, 0.02, 0.02};
  s.walls.push_back(Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"});
  const double r = 1e-3;
  scene.particles.add(0, r, s.materials[0], 0, {8.5e-3, 5e-3, 2.999e-3}, {1.0, 0, 0}, {0, 300.0, 0});  // A
  scene.particles.add(1, r, s.materials[0], 0, {8.5e-3, 5e-3, 0.9995e-3}, {1.0, 0, 0}, {0, 0, 0});   // B
  DemSystem ref(s, scene.particles);
  DecompositionSettings split;
  split.ranks = {process_count(), 1, 1};  // boundaries at x = 20 mm k / n: 10 mm is one
  split.balance_threshold = 1e9;          // two particles: balancing would chase them
  std::unique_ptr<Halo> halo = make_halo(s, split);
  DemSystem sys(s, scene.particles, halo.get());
  auto owner_of_a = [&] {
    int mine = 0;
    for (std::size_t i = 0; i < sys.owned_count(); ++i) mine |= sys.particles().id[i] == 0;
    int owner = mine ? rank() : 0;
    MPI_Allreduce(MPI_IN_PLACE, &owner, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return owner;
  };
  const int before = owner_of_a();
  for (std::uint64_t step = 1; step <= 3000; ++step) {
    ref.step();
    sys.step();
    expect_same_owned_state(sys, ref, step);
    if (HasFatalFailure()) return;
  }
  EXPECT_NE(owner_of_a(), before) << "the pair did not cross a process boundary";
  const DemSystem::State st = sys.state();
  if (rank() == 0) {
    // A's spring on B and B's on the floor are set (sliding contacts), and equal the
    // reference's, bit for bit.
    const DemSystem::State one = ref.state();
    ASSERT_EQ(st.nbr, one.nbr);
    ASSERT_FALSE(st.xi.empty());
    EXPECT_GT(std::abs(st.xi[0]), 0.0);
    EXPECT_TRUE(std::equal(st.xi.begin(), st.xi.end(), one.xi.begin(), one.xi.end()));
    ASSERT_FALSE(st.wall_xi.empty());
    EXPECT_TRUE(std::equal(st.wall_xi.begin(), st.wall_xi.end(), one.wall_xi.begin(), one.wall_xi.end()));
  }
}

TEST(Mpi, MovingTheBoundariesBalancesAPileSplitAlongItsHeight) {
  // The DEM benchmark's lattice fills the lower half of its box: split along z into equal
  // slabs, the top processes hold nothing. With balancing the boundaries move to the
  // quantiles; the state stays the one-process state bit for bit.
  Scene scene = parse_scene(bench::dem_bench_scene(2000, 1000), "bench scene");
  DecompositionSettings fixed;
  fixed.ranks = {1, 1, process_count()};
  fixed.balance_threshold = 1e9;
  DecompositionSettings balanced = fixed;
  balanced.balance_threshold = 0.1;
  std::unique_ptr<Halo> a = make_halo(scene.settings, fixed), b = make_halo(scene.settings, balanced);
  DemSystem sa(scene.settings, scene.particles, a.get()), sb(scene.settings, scene.particles, b.get());
  const DecompositionReport ra = report(*a), rb = report(*b);
  EXPECT_EQ(ra.rebalances, 0);
  EXPECT_GE(rb.rebalances, 1);
  EXPECT_LT(rb.imbalance, 0.5 * ra.imbalance) << "equal slabs " << ra.imbalance << ", balanced " << rb.imbalance;
  run_side_by_side(scene, 600, balanced);
}

TEST(Mpi, AResumeThatMovesTheBoundariesContinuesBitForBit) {
  // The system is built from the lattice stretched over the whole height (balanced for that),
  // then given the state of the lattice in the lower half: the rebuild of the restore moves
  // the boundaries and particles migrate before the run goes on, side by side with one process.
  Scene scene = parse_scene(bench::dem_bench_scene(2000, 1000), "bench scene");
  Scene stretched = scene;
  for (double& z : stretched.particles.z) z = 2.0 * z;
  DecompositionSettings split;
  split.ranks = {1, 1, process_count()};
  DemSystem ref(scene.settings, scene.particles);
  for (int s = 0; s < 50; ++s) ref.step();
  std::unique_ptr<Halo> halo = make_halo(scene.settings, split);
  DemSystem sys(stretched.settings, stretched.particles, halo.get());
  const int moved_before = report(*halo).rebalances;
  sys.restore(ref.state());
  EXPECT_GT(report(*halo).rebalances, moved_before) << "the restore did not move the boundaries";
  for (std::uint64_t s = 51; s <= 400; ++s) {
    ref.step();
    sys.step();
    expect_each_particle_owned_once(sys, scene.particles.size(), s);
    expect_same_owned_state(sys, ref, s);
    if (HasFatalFailure()) return;
  }
  EXPECT_EQ(sys.rebuilds(), ref.rebuilds());
}

// Under mpirun a scene's random packing is built near each process's box only (the tiles whose
// centres it owns, the neighbours' spheres by Halo::share_near): every process keeps exactly the
// spheres of its box that one process builds, with their ids, after a lattice it must avoid.
TEST(Mpi, EachProcessBuildsItsShareOfARandomPackingAsOneProcessDoes) {
  const std::string text = R"(
[simulation]
dt = 1e-5
steps = 10
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.25
restitution = 0.5
friction = 0.5
[[generate]]
kind = "lattice"
material = "glass"
radius = 0.002
region_min = [0, 0, 0]
region_max = [0.1, 0.1, 0.02]
spacing = 0.005
[[generate]]
kind = "random"
material = "glass"
radius_min = 0.001
radius_max = 0.0025
region_min = [0, 0, 0.015]
region_max = [0.1, 0.1, 0.1]
count = 12000
)";
  const Scene whole = parse_scene(text, "s.toml");
  std::unique_ptr<Halo> halo;
  const Scene part = parse_scene(text, "s.toml", ".", [&](const Scene& sc) -> std::optional<SceneShare> {
    halo = make_halo(sc.settings, sc.parallel);
    Halo* h = halo.get();
    return SceneShare{[h](Vec3 x) { return h->owns(x[0], x[1], x[2]); }, h->owned_box(),
                      [h](std::span<const double> rows, std::size_t fields, double width) { return h->share_near(rows, fields, width); }};
  });
  ASSERT_TRUE(halo);
  EXPECT_EQ(part.sphere_count, whole.sphere_count);
  std::size_t expected = 0;
  for (std::size_t i = 0; i < whole.particles.size(); ++i)
    expected += halo->owns(whole.particles.x[i], whole.particles.y[i], whole.particles.z[i]);
  ASSERT_EQ(part.particles.size(), expected) << "process " << rank();
  for (std::size_t i = 0; i < part.particles.size(); ++i) {
    const std::uint32_t id = part.particles.id[i];
    ASSERT_LT(id, whole.particles.size());
    for (auto member : kParticleArrays)
      ASSERT_EQ((part.particles.*member)[i], (whole.particles.*member)[id]) << "process " << rank() << ", particle " << id;
  }
  double held[1] = {double(part.particles.size())};
  halo->sum(held);
  EXPECT_EQ(held[0], double(whole.particles.size()));
  EXPECT_GT(whole.particles.size(), 12000u);
}

TEST(Mpi, ASplitThatDoesNotFitTheDomainIsRefusedByName) {
  Scene scene = load_scene(std::string(CASCADE_SCENES) + "/settling_pile.toml");
  DecompositionSettings split;
  split.ranks = {process_count(), 1, 1};
  scene.settings.domain.max[0] = scene.settings.domain.min[0] + 0.006 * process_count();  // boxes of 6 mm
  for (std::size_t i = 0; i < scene.particles.size(); ++i) scene.particles.x[i] = 0.003;
  std::unique_ptr<Halo> halo = make_halo(scene.settings, split);
  try {
    DemSystem sys(scene.settings, scene.particles, halo.get());
    FAIL() << "accepted sub-domains narrower than two ghost layers";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("use fewer processes along x"), std::string::npos) << e.what();
  }
  split.ranks = {process_count() + 1, 1, 1};
  EXPECT_THROW((void)make_halo(scene.settings, split), Error);
}

}  // namespace
}  // namespace cascade

int main(int argc, char** argv) {
  cascade::init_processes(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (cascade::process_rank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());  // one report, from process 0
  }
  if (cascade::process_count() < 2) {
    std::fprintf(stderr, "test_mpi: run me under mpirun with at least 2 processes (ctest does)\n");
    return 1;
  }
  int status = RUN_ALL_TESTS();
  MPI_Allreduce(MPI_IN_PLACE, &status, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  cascade::finalize_processes();
  return status;
}
