// The two ways frames are written ([output] format): binary (appended, zlib-compressed blocks)
// and ASCII hold the same frame — positions to the bit, the fields to Float32 — as Cascade's own
// reader sees them (VTK's reader checks every kind of file in tests/io/vtk_outputs.sh); a
// damaged binary frame is refused with its file named, never read past its end.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "cascade/core/error.hpp"
#include "cascade/io/contact_output.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/io/frame_reader.hpp"
#include "cascade/io/scene.hpp"

namespace cascade {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cascade_vtk_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// 12,000 spheres on a jittered lattice with varied sizes, velocities and spins: the position
// array (288 kB) spans two compressed blocks.
DemSystem::State lattice_state() {
  Material m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = 5e7;
  m.poisson_ratio = 0.25;
  m.restitution = 0.3;
  m.friction = 0.5;
  DemSettings s;
  s.dt = 1e-6;
  s.materials = {m};
  s.domain = {{0, 0, 0}, {0.06, 0.06, 0.12}};
  Particles p;
  std::uint32_t id = 0;
  for (int k = 0; k < 30; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i, ++id) {
        const double q = std::sin(0.7 * id) * 1e-4;
        p.add(id, 1e-3 + 0.3 * q, m, 0, {0.0015 + 0.003 * i + q, 0.0015 + 0.003 * j - q, 0.0015 + 0.003 * k},
              {std::cos(1.3 * id), q * 1e4, -0.1 * id}, {q, 2.0, -std::sin(double(id))});
      }
  DemSystem sys(s, p);
  return sys.state();
}

TEST(VtkFrames, BinaryAndAsciiHoldTheSameFrame) {
  const fs::path bin = scratch("binary"), txt = scratch("ascii");
  const DemSystem::State state = lattice_state();
  const std::vector<ContactRecord> none;
  const ContactFields fields = contact_fields(state, none);
  const std::string name = write_particles_vtp(bin.string(), state, &fields, VtkFormat::binary);
  ASSERT_EQ(write_particles_vtp(txt.string(), state, &fields, VtkFormat::ascii), name);
  EXPECT_NE(slurp(bin / name).find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  EXPECT_NE(slurp(txt / name).find("format=\"ascii\""), std::string::npos);
  const Frame b = read_frame_vtp((bin / name).string()), a = read_frame_vtp((txt / name).string());
  ASSERT_EQ(b.points, 12000u);
  ASSERT_EQ(a.points, 12000u);
  ASSERT_EQ(b.position.size(), a.position.size());
  const Particles& p = state.particles;
  for (std::size_t i = 0; i < b.points; ++i) {
    ASSERT_EQ(b.position[3 * i], p.x[i]) << i;  // the bits of the state, in both
    ASSERT_EQ(b.position[3 * i + 2], p.z[i]) << i;
    ASSERT_EQ(a.position[3 * i + 1], p.y[i]) << i;
  }
  for (const char* array : {"id", "radius", "velocity", "angular_velocity", "force", "material", "stress", "coordination"}) {
    ASSERT_TRUE(b.has(array) && a.has(array)) << array;
    const std::vector<double>& vb = b.point_data.at(array);
    const std::vector<double>& va = a.point_data.at(array);
    ASSERT_EQ(vb.size(), va.size()) << array;
    for (std::size_t k = 0; k < vb.size(); ++k)
      ASSERT_NEAR(vb[k], va[k], 1e-7 * std::abs(va[k])) << array << " value " << k;  // Float32 against 9 digits
  }
  for (std::size_t i = 0; i < b.points; ++i) {
    ASSERT_EQ(b.point_data.at("id")[i], double(p.id[i]));
    ASSERT_EQ(b.point_data.at("velocity")[3 * i], double(static_cast<float>(p.vx[i])));
  }
  // Compressed, the frame is well under a third of its text.
  EXPECT_LT(3 * fs::file_size(bin / name), fs::file_size(txt / name));
  fs::remove_all(bin);
  fs::remove_all(txt);
}

std::string error_reading(const fs::path& file, const std::string& bytes) {
  { std::ofstream(file, std::ios::binary) << bytes; }
  try {
    (void)read_frame_vtp(file.string());
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(VtkFrames, ADamagedBinaryFrameIsRefusedByName) {
  const fs::path dir = scratch("damaged");
  const std::string name = write_particles_vtp(dir.string(), lattice_state(), nullptr, VtkFormat::binary);
  const std::string good = slurp(dir / name);
  const fs::path file = dir / "bad.vtp";
  ASSERT_EQ(error_reading(file, good), "");
  const std::size_t data = good.find('_', good.find("<AppendedData")) + 1;
  // Cut anywhere: in the XML, in a header, in a block.
  for (std::size_t cut = 0; cut < good.size(); cut += good.size() / 61 + 1) {
    const std::string e = error_reading(file, good.substr(0, cut));
    EXPECT_NE(e.find("bad.vtp"), std::string::npos) << "cut at " << cut << ": " << e;
  }
  // The position array's header: blocks, block size, last block, compressed sizes.
  auto with_word = [&](std::size_t word, std::uint64_t v) {
    std::string b = good;
    std::memcpy(b.data() + data + 8 * word, &v, 8);
    return b;
  };
  std::string e = error_reading(file, with_word(0, std::uint64_t{1} << 60));
  EXPECT_NE(e.find("more blocks than the file holds"), std::string::npos) << e;
  e = error_reading(file, with_word(1, std::uint64_t{1} << 40));
  EXPECT_NE(e.find("bad.vtp: DataArray position"), std::string::npos) << e;
  e = error_reading(file, with_word(3, std::uint64_t{1} << 62));
  EXPECT_NE(e.find("larger than the file"), std::string::npos) << e;
  // A flipped byte inside the first block's zlib stream.
  std::string flipped = good;
  flipped[data + 8 * 5 + 40] = static_cast<char>(flipped[data + 8 * 5 + 40] ^ 0x5a);
  e = error_reading(file, flipped);
  EXPECT_NE(e.find("bad.vtp: DataArray position: block 0 is not the zlib data it claims to be"), std::string::npos) << e;
  // An offset past the data, a type Cascade never writes.
  std::string offset = good;
  offset.replace(offset.find("offset=\"0\""), 10, "offset=\"99999999\"");
  e = error_reading(file, offset);
  EXPECT_NE(e.find("outside the appended data"), std::string::npos) << e;
  std::string type = good;
  type.replace(type.find("type=\"Float64\""), 14, "type=\"Float16\"");
  e = error_reading(file, type);
  EXPECT_NE(e.find("Float16"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(VtkFrames, TheFormatIsAnOutputKey) {
  const std::string head = R"(
[simulation]
dt = 1e-6
steps = 10
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
friction = 0.4
[[particles]]
material = "glass"
radius = 0.01
position = [0.5, 0.5, 0.5]
[output]
)";
  EXPECT_EQ(parse_scene(head, "s.toml").output.format, VtkFormat::binary);
  EXPECT_EQ(parse_scene(head + "format = \"ascii\"\n", "s.toml").output.format, VtkFormat::ascii);
  try {
    (void)parse_scene(head + "format = \"vtu\"\n", "s.toml");
    FAIL() << "format = \"vtu\" was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml:20"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not one of: binary, ascii"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cascade
