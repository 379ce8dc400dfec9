// The domain decomposition against one process: run under mpirun -np 2 and -np 4 (ctest does).
// Every process also runs the whole scene alone, so the reference is at hand everywhere.
#include <mpi.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <vector>

#include "cascade/dem/dem_system.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/parallel/processes.hpp"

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

}  // namespace
}  // namespace cascade

int main(int argc, char** argv) {
  cascade::init_processes(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (cascade::process_rank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());  // one report, from process 0
  }
  int status = RUN_ALL_TESTS();
  MPI_Allreduce(MPI_IN_PLACE, &status, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  cascade::finalize_processes();
  return status;
}
