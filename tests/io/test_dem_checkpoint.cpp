// Sphere checkpoints across format versions: version 1 kept the forces with gravity, version 2
// without it, version 3 added the flow counters, version 4 (this Cascade) the energy ledger; a
// version 1 file is converted, one from a newer Cascade refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "cascade/core/error.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/io/dem_output.hpp"

namespace cascade {
namespace {

namespace fs = std::filesystem;

DemSettings resting_on_a_plane() {
  DemSettings s;
  s.dt = 1e-6;
  s.gravity = {0.3, 0, -9.81};
  s.domain = Box{{-0.1, -0.1, 0}, {0.1, 0.1, 0.2}};
  Material m;
  m.name = "glass";
  m.density = 2500, m.youngs_modulus = 5e7, m.poisson_ratio = 0.3, m.restitution = 0.5, m.friction = 0.4;
  s.materials = {m};
  Wall floor;
  floor.point = {0, 0, 0}, floor.normal = {0, 0, 1}, floor.label = "floor";
  s.walls = {floor};
  return s;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The checkpoint at `path` with its format version (after the 12-byte magic) replaced.
// The file relabelled as `version`; before version 4 without the ledger (a double before the
// flow counters), before 3 without the flow counters of a run with no insertion (next id, four
// empty arrays: 40 bytes before the 12-byte trailer).
fs::path with_version(const fs::path& path, std::uint32_t version) {
  std::string bytes = slurp(path);
  std::memcpy(&bytes[12], &version, sizeof version);
  if (version < 4) bytes.erase(bytes.size() - 12 - 40 - 8, 8);
  if (version < 3) bytes.erase(bytes.size() - 12 - 40, 40);
  char name[32];  // (std::string concatenation here draws a false -Wrestrict from GCC 12)
  std::snprintf(name, sizeof name, "v%u.bin", static_cast<unsigned>(version));
  const fs::path out = path.parent_path() / name;
  std::ofstream(out, std::ios::binary) << bytes;
  return out;
}

TEST(SphereCheckpoint, VersionOneForcesLoseTheirGravityAndNewerVersionsAreRefused) {
  const fs::path dir = fs::temp_directory_path() / ("cascade_ckpt_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  DemSettings s = resting_on_a_plane();
  s.energy_ledger = true;
  Particles p;
  p.add(0, 0.001, s.materials[0], 0, {0, 0, 0.000999}, {0, 0, 0}, {0, 0, 0});  // pressed into the floor
  p.add(1, 0.001, s.materials[0], 0, {0.05, 0, 0.05}, {0, 0, 0}, {0, 0, 0});   // falling
  DemSystem sys(s, p);
  sys.advance(10);
  const fs::path file = write_checkpoint(dir.string(), sys.state(), s);
  const DemSystem::State now = read_checkpoint(file.string(), s);
  ASSERT_EQ(now.particles.size(), 2u);
  EXPECT_GT(now.particles.fz[0], 0.0) << "the floor pushes";
  EXPECT_EQ(now.particles.fz[1], 0.0) << "gravity is not in the stored force";
  EXPECT_EQ(now.gravity, s.gravity);
  EXPECT_GT(now.dissipated, 0.0) << "the floor's dashpot";
  EXPECT_EQ(now.dissipated, sys.stats().dissipated);

  const DemSystem::State old = read_checkpoint(with_version(file, 1).string(), s);
  for (std::size_t i = 0; i < 2; ++i) {
    const double m = 1.0 / now.particles.inv_mass[i];
    EXPECT_EQ(old.particles.fx[i], now.particles.fx[i] - m * s.gravity[0]);
    EXPECT_EQ(old.particles.fz[i], now.particles.fz[i] - m * s.gravity[2]);
    EXPECT_EQ(old.particles.x[i], now.particles.x[i]);
  }

  const DemSystem::State two = read_checkpoint(with_version(file, 2).string(), s);
  EXPECT_EQ(two.particles.fz, now.particles.fz) << "version 2: the same, without the flow counters";
  const DemSystem::State three = read_checkpoint(with_version(file, 3).string(), s);
  EXPECT_EQ(three.particles.fz, now.particles.fz) << "version 3: the same, without the ledger";
  EXPECT_EQ(three.dissipated, 0.0);

  // A damaged ledger (not a number) is refused by the restore, saying what.
  {
    std::string bytes = slurp(file);
    const double nan = std::nan("");
    std::memcpy(&bytes[bytes.size() - 12 - 40 - 8], &nan, sizeof nan);
    const fs::path damaged = dir / "damaged_ledger.bin";
    std::ofstream(damaged, std::ios::binary) << bytes;
    DemSystem fresh(s, p);
    try {
      fresh.restore(read_checkpoint(damaged.string(), s));
      FAIL() << "a ledger that is not a number was restored";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("the dissipated energy is not a finite number"), std::string::npos) << e.what();
    }
  }

  const fs::path newer = with_version(file, 5);
  try {
    (void)read_checkpoint(newer.string(), s);
    FAIL() << "a version 5 checkpoint was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(newer.string() + ": checkpoint format version 5, this Cascade reads versions 1 to 4"),
              std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// Two spheres that roll and slide against each other and on the floor: every spring is set.
DemSystem sliding_pair(const DemSettings& s) {
  Particles p;
  p.add(0, 0.001, s.materials[0], 0, {0, 0, 0.000999}, {0.2, 0, 0}, {0, 0, 0});
  p.add(1, 0.001, s.materials[0], 0, {0.001999, 0, 0.000999}, {-0.1, 0.05, 0}, {0, 30, 0});
  return DemSystem(s, p);
}

TEST(SphereCheckpoint, TheStoredSpringsAreWhatTheResumedRunUses) {
  // A resume from the checkpoint continues the run bit for bit; the same checkpoint with its
  // springs changed continues differently — so the springs are read and used, not rebuilt
  // from zero (with the springs lost, both resumes would agree).
  const fs::path dir = fs::temp_directory_path() / ("cascade_springs_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const DemSettings s = resting_on_a_plane();
  DemSystem whole = sliding_pair(s);
  whole.advance(40);  // inside the spheres' impact (about 130 steps long), both on the floor
  const DemSystem::State checkpointed = whole.state();
  ASSERT_FALSE(checkpointed.xi.empty());
  ASSERT_FALSE(checkpointed.wall_xi.empty());
  auto any_set = [](const std::vector<double>& v) { return std::any_of(v.begin(), v.end(), [](double x) { return x != 0.0; }); };
  ASSERT_TRUE(any_set(checkpointed.xi) && any_set(checkpointed.wall_xi)) << "the scene must have set springs at the checkpoint";
  const fs::path file = write_checkpoint(dir.string(), checkpointed, s);
  whole.advance(300);

  auto resumed = [&](auto change) {
    DemSystem sys = sliding_pair(s);
    DemSystem::State st = read_checkpoint(file.string(), s);
    change(st);
    sys.restore(std::move(st));
    sys.advance(300);
    return sys.state();
  };
  const DemSystem::State same = resumed([](DemSystem::State&) {});
  const DemSystem::State end = whole.state();
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(same.particles.x[i], end.particles.x[i]);
    EXPECT_EQ(same.particles.vx[i], end.particles.vx[i]);
    EXPECT_EQ(same.particles.wy[i], end.particles.wy[i]);
  }
  for (auto springs : {&DemSystem::State::xi, &DemSystem::State::wall_xi}) {
    const DemSystem::State other = resumed([&](DemSystem::State& st) {
      for (double& x : st.*springs) x = 0.0;  // the springs a resume that ignored them would have
    });
    bool differs = false;
    for (std::size_t i = 0; i < 2; ++i) differs = differs || other.particles.vx[i] != end.particles.vx[i] || other.particles.wy[i] != end.particles.wy[i];
    EXPECT_TRUE(differs) << (springs == &DemSystem::State::xi ? "pair" : "wall") << " springs were not used on resume";
  }
  // Springs that are not numbers are a damaged file, refused by name.
  DemSystem sys = sliding_pair(s);
  DemSystem::State nan = read_checkpoint(file.string(), s);
  for (double& x : nan.xi) x = std::nan("");
  try {
    sys.restore(std::move(nan));
    ADD_FAILURE() << "NaN springs were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a contact spring is not a finite number"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cascade
