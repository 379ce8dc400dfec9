// Sphere checkpoints: the reader, then (when the particle count fits) the restore's checks on
// what the file says — offsets, indices, masses, ids, finite numbers — and one step from it.
// A parallel checkpoint's index (CASCADE-CIDX) is read as such (its pieces are missing); a
// piece (CASCADE-CPCE) is read through an index written for it, then restored and stepped.
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/io/dem_output.hpp"
#include "fuzz_input.hpp"

namespace {

// Two materials, one floor, two particles: the scene the seed checkpoints were written for.
cascade::DemSettings settings() {
  cascade::DemSettings s;
  s.dt = 1e-6;
  s.gravity = {0, 0, -9.81};
  s.domain = cascade::Box{{-0.1, -0.1, 0}, {0.1, 0.1, 0.2}};
  cascade::Material m;
  m.name = "glass";
  // e = 1: no damping to solve for, so a system costs microseconds, not the 0.1 s of the
  // restitution bisection (the materials' values are not in the checkpoint, only their count).
  m.density = 2500, m.youngs_modulus = 5e7, m.poisson_ratio = 0.3, m.restitution = 1.0, m.friction = 0.4;
  s.materials = {m, m};
  s.walls = {cascade::Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  return s;
}

cascade::Particles two_spheres(const cascade::DemSettings& s) {
  cascade::Particles p;
  p.add(0, 0.001, s.materials[0], 0, {0, 0, 0.01}, {0, 0, 0}, {0, 0, 0});
  p.add(1, 0.001, s.materials[1], 1, {0.01, 0, 0.01}, {0, 0, 0}, {0, 0, 0});
  return p;
}

// The pieces of a parallel checkpoint: `index` read, and (a few particles) restored and stepped.
void read_pieces(const std::string& index, const cascade::DemSettings& s) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const cascade::Box everywhere{{-kInf, -kInf, -kInf}, {kInf, kInf, kInf}};
  cascade::DemSystem::LocalState st =
      cascade::read_checkpoint_pieces(index, s, nullptr, [](cascade::Vec3) { return true; }, everywhere);
  if (st.count > 16) return;
  cascade::DemSystem sys(s, two_spheres(s));
  sys.restore(std::move(st));
  sys.step();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const cascade::DemSettings s = settings();
  const std::string_view text = cascade::fuzz::text(data, size);
  if (text.starts_with("CASCADE-CIDX")) {
    try {
      read_pieces(cascade::fuzz::as_file(data, size, "checkpoint_index.bin"), s);
    } catch (const cascade::Error&) {
    }
    return 0;
  }
  if (text.starts_with("CASCADE-CPCE") && size >= 40) {
    // The index this piece claims (its step and count, after magic and version): piece 0 of 1.
    std::uint64_t step = 0, count = 0;
    std::memcpy(&step, data + 16, 8);
    std::memcpy(&count, data + 32, 8);
    if (count >= 0x80000000ull) count = 0;
    const std::string piece = cascade::fuzz::as_file(data, size, "piece");
    const std::string dir = std::filesystem::path(piece).parent_path().string();
    const std::string index = cascade::checkpoint_path(dir, step);
    std::error_code ec;
    std::filesystem::rename(piece, index + ".p0", ec);
    if (ec) return 0;
    cascade::DemSystem::LocalState header;
    header.step = step, header.total = count;
    const cascade::CheckpointPiece whole{count, {{-1e300, -1e300, -1e300}, {1e300, 1e300, 1e300}}};
    try {
      cascade::write_checkpoint_index(dir, header, s, nullptr, {&whole, 1});
      read_pieces(index, s);
    } catch (const cascade::Error&) {
    }
    std::filesystem::remove(index, ec);
    std::filesystem::remove(index + ".p0", ec);
    return 0;
  }
  try {
    cascade::DemSystem::State st = cascade::read_checkpoint(cascade::fuzz::as_file(data, size, "checkpoint.bin"), s);
    if (st.particles.size() != 2) return 0;
    cascade::DemSystem sys(s, two_spheres(s));
    sys.restore(std::move(st));
    sys.step();
  } catch (const cascade::Error&) {
  }
  return 0;
}
