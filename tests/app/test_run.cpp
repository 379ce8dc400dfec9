// `cascade run` end to end: outputs that parse, checkpoints that resume bit for bit, the same
// result for 1 and 2 threads, and clear errors.
#include <gtest/gtest.h>

#include <expat.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <functional>
#include <fstream>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "cascade/gpu/gpu_backend.hpp"
#include "support/command.hpp"

namespace {

using cascade::testing::CommandResult;
using cascade::testing::run;
using cascade::testing::scratch;
using cascade::testing::write;

const std::string kPile = std::string(CASCADE_SCENES) + "/settling_pile.toml";

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Parses XML with expat; collects for each DataArray Name the number of values it holds and
// the attributes of every element. A binary file's XML is what comes before its AppendedData
// (raw bytes, not XML); an appended array's count is read from its zlib header (UInt64 blocks,
// block size, last partial block) and its type's size.
struct Xml {
  bool ok = false;
  std::string error;
  std::map<std::string, std::size_t> values;          // DataArray name -> number of values
  std::vector<std::map<std::string, std::string>> elements;
  std::string current;
  std::string text;
  std::string appended;
};

std::size_t appended_count(const std::string& appended, const std::map<std::string, std::string>& array) {
  const std::size_t at = std::stoul(array.at("offset"));
  std::uint64_t h[3] = {0, 0, 0};
  if (appended.size() < at + sizeof h) return ~std::size_t{0};
  std::memcpy(h, appended.data() + at, sizeof h);
  const std::uint64_t bytes = h[0] == 0 ? 0 : (h[0] - 1) * h[1] + (h[2] != 0 ? h[2] : h[1]);
  const std::string& type = array.at("type");
  const std::size_t size = type == "Float64" || type == "Int64" ? 8 : 4;
  return static_cast<std::size_t>(bytes / size);
}

Xml parse_xml(const std::string& file) {
  const std::size_t data = file.find("<AppendedData");
  const std::string doc = data == std::string::npos ? file : file.substr(0, data) + "</VTKFile>\n";
  const std::string appended = data == std::string::npos ? "" : file.substr(file.find('_', data) + 1);
  Xml x;
  XML_Parser p = XML_ParserCreate(nullptr);
  x.appended = appended;
  XML_SetUserData(p, &x);
  XML_SetElementHandler(
      p,
      [](void* d, const XML_Char* name, const XML_Char** attr) {
        auto& xml = *static_cast<Xml*>(d);
        std::map<std::string, std::string> a{{"", name}};
        for (int i = 0; attr[i]; i += 2) a[attr[i]] = attr[i + 1];
        xml.elements.push_back(a);
        if (std::string(name) == "DataArray") xml.current = a["Name"], xml.text.clear();
        if (std::string(name) == "DataArray" && a["format"] == "appended")
          xml.values[a["Name"]] = appended_count(xml.appended, a), xml.current.clear();
      },
      [](void* d, const XML_Char* name) {
        auto& xml = *static_cast<Xml*>(d);
        if (std::string(name) != "DataArray" || xml.current.empty()) return;
        std::istringstream in(xml.text);
        std::string token;
        std::size_t count = 0;
        while (in >> token) ++count;
        xml.values[xml.current] = count;
        xml.current.clear();
      });
  XML_SetCharacterDataHandler(p, [](void* d, const XML_Char* s, int len) {
    auto& xml = *static_cast<Xml*>(d);
    if (!xml.current.empty()) xml.text.append(s, static_cast<std::size_t>(len));
  });
  x.ok = XML_Parse(p, doc.data(), static_cast<int>(doc.size()), 1) == XML_STATUS_OK;
  if (!x.ok) x.error = XML_ErrorString(XML_GetErrorCode(p));
  XML_ParserFree(p);
  return x;
}

TEST(Run, WritesVtkFramesThatParseAndCsvFiles) {
  const auto dir = scratch("run_outputs");
  const CommandResult r = run("run " + kPile + " --steps 2000 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("particle-steps/s"), std::string::npos) << r.output;
  int frames = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".vtp" || name == "walls.vtp") continue;
    ++frames;
    const Xml x = parse_xml(slurp(entry.path()));
    ASSERT_TRUE(x.ok) << name << ": " << x.error;
    EXPECT_EQ(x.values.at("position"), 3u * 400u);
    EXPECT_EQ(x.values.at("velocity"), 3u * 400u);
    EXPECT_EQ(x.values.at("angular_velocity"), 3u * 400u);
    EXPECT_EQ(x.values.at("force"), 3u * 400u);
    EXPECT_EQ(x.values.at("id"), 400u);
    EXPECT_EQ(x.values.at("radius"), 400u);
    EXPECT_EQ(x.values.at("material"), 400u);
  }
  EXPECT_EQ(frames, 3);  // steps 0, 1000, 2000
  const Xml walls = parse_xml(slurp(dir / "walls.vtp"));
  ASSERT_TRUE(walls.ok) << walls.error;
  EXPECT_EQ(walls.values.at("connectivity"), 4u * 6u);
  const Xml pvd = parse_xml(slurp(dir / "particles.pvd"));
  ASSERT_TRUE(pvd.ok) << pvd.error;
  int datasets = 0;
  for (const auto& e : pvd.elements)
    if (e.at("") == "DataSet") {
      ++datasets;
      EXPECT_TRUE(std::filesystem::exists(dir / e.at("file"))) << e.at("file");
    }
  EXPECT_EQ(datasets, 3);

  std::istringstream stats(slurp(dir / "stats.csv"));
  std::string line;
  std::getline(stats, line);
  EXPECT_EQ(line, "step,time,kinetic,rotational,potential,elastic,contacts,max_overlap");
  int rows = 0;
  while (std::getline(stats, line)) ++rows;
  EXPECT_EQ(rows, 3);
  std::istringstream traj(slurp(dir / "trajectory.csv"));
  std::getline(traj, line);
  EXPECT_EQ(line, "step,time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz");
  rows = 0;
  while (std::getline(traj, line)) ++rows;
  EXPECT_EQ(rows, 2 * 3);  // ids 0 and 5 at three frames
}

TEST(Run, MeshScenesWriteTheirTrianglesAndRunEveryExample) {
  const auto dir = scratch("run_mesh");
  const std::string cubes = std::string(CASCADE_SCENES) + "/cubes-on-plane.toml";
  const std::string traced = write("run_mesh_traced.toml", slurp(cubes) + "trajectory = [0, 3]\n").string();
  const CommandResult r = run("run " + traced + " --steps 200 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("pre-check"), std::string::npos) << r.output;
  std::istringstream traj(slurp(dir / "trajectory.csv"));
  std::string header;
  std::getline(traj, header);
  EXPECT_EQ(header, "step,time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz");
  int rows = 0;
  for (std::string line; std::getline(traj, line);) ++rows;
  EXPECT_EQ(rows, 2 * 2);  // ids 0 and 3 at steps 0 and 200
  const Xml x = parse_xml(slurp(dir / "particles_000200.vtp"));
  ASSERT_TRUE(x.ok) << x.error;
  const std::size_t cubes_n = x.values.at("id") / 12;  // one id per triangle, 12 per cube
  ASSERT_GT(cubes_n, 10u);
  EXPECT_EQ(x.values.at("position"), 3u * 8u * cubes_n);
  EXPECT_EQ(x.values.at("connectivity"), 3u * 12u * cubes_n);
  EXPECT_EQ(x.values.at("offsets"), 12u * cubes_n);
  std::istringstream stats(slurp(dir / "stats.csv"));
  std::string line;
  std::getline(stats, line);
  EXPECT_EQ(line, "step,time,kinetic,rotational,potential,elastic,contacts,max_overlap");
  for (const char* scene : {"hopper-granulates.toml", "two-particles-crash.toml"}) {
    const CommandResult e = run("run " + std::string(CASCADE_SCENES) + "/" + scene + " --steps 50 --out " + dir.string());
    EXPECT_EQ(e.status, 0) << scene << ": " << e.output;
  }
}

// The particle models through `cascade run`: frames with the model's fields, the SPH wall
// particles, stats.csv with the probe columns, every example scene, and resuming bit for bit.
TEST(Run, ModelScenesWriteTheirFieldsAndProbes) {
  const auto dir = scratch("run_sph");
  const std::string dam = std::string(CASCADE_SCENES) + "/sph-dam-break.toml";
  const CommandResult r = run("run " + dam + " --steps 100 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("boundary particles"), std::string::npos) << r.output;
  const Xml x = parse_xml(slurp(dir / "particles_000100.vtp"));
  ASSERT_TRUE(x.ok) << x.error;
  EXPECT_EQ(x.values.at("id"), 6400u);
  EXPECT_EQ(x.values.at("position"), 3u * 6400u);
  EXPECT_EQ(x.values.at("density"), 6400u);
  EXPECT_EQ(x.values.at("pressure"), 6400u);
  const Xml b = parse_xml(slurp(dir / "boundary.vtp"));
  ASSERT_TRUE(b.ok) << b.error;
  EXPECT_GT(b.values.at("id"), 1000u);
  std::istringstream stats(slurp(dir / "stats.csv"));
  std::string line;
  std::getline(stats, line);
  EXPECT_EQ(line, "step,time,kinetic,potential,max_density_error,mean_density_error,max_speed,front");
  std::getline(stats, line);
  EXPECT_EQ(line.substr(line.rfind(',') + 1), "0.14235");  // the column's front at x = L - dx/2
  const auto jelly = scratch("run_jelly");
  const CommandResult j = run("run " + std::string(CASCADE_SCENES) + "/spring-mass-jelly.toml --steps 400 --out " +
                              jelly.string());
  ASSERT_EQ(j.status, 0) << j.output;
  std::istringstream js(slurp(jelly / "stats.csv"));
  std::getline(js, line);
  EXPECT_EQ(line, "step,time,kinetic,potential,elastic,contacts,max_overlap,jelly_x,jelly_y,jelly_z,energy");
  const auto fire = scratch("run_fire");
  const CommandResult f = run("run " + std::string(CASCADE_SCENES) + "/fire-campfire.toml --steps 100 --out " + fire.string());
  ASSERT_EQ(f.status, 0) << f.output;
  std::istringstream fs(slurp(fire / "stats.csv"));
  std::getline(fs, line);
  EXPECT_EQ(line, "step,time,kinetic,potential,particles,emitted,mean_temperature,max_temperature,plume_x,plume_y,"
                  "plume_z,flame_top,hot");
  const Xml fx = parse_xml(slurp(fire / "particles_000100.vtp"));
  ASSERT_TRUE(fx.ok) << fx.error;
  EXPECT_EQ(fx.values.at("id"), 10000u);  // 20,000/s for 0.5 s, none dead yet
  EXPECT_EQ(fx.values.at("temperature"), 10000u);
  EXPECT_EQ(fx.values.at("age"), 10000u);
}

// scenes/vortex-ring.toml: the probe `ring` (centroid) moves at Kelvin's speed within 5 %.
TEST(Run, TheVortexRingSceneMovesAtKelvinsSpeed) {
  const auto dir = scratch("run_vortex_ring");
  const CommandResult r = run("run " + std::string(CASCADE_SCENES) + "/vortex-ring.toml --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream stats(slurp(dir / "stats.csv"));
  std::string line, last;
  std::getline(stats, line);
  EXPECT_EQ(line, "step,time,vortons,strength_x,strength_y,strength_z,max_speed,ring_x,ring_y,ring_z");
  while (std::getline(stats, line)) last = line;
  std::vector<double> v;
  std::istringstream row(last);
  for (std::string c; std::getline(row, c, ',');) v.push_back(std::stod(c));
  ASSERT_EQ(v.size(), 10u);
  const double kelvin = 1.0 / (4 * 3.14159265358979) * (std::log(8 / 0.1) - 0.25);
  EXPECT_NEAR(v[9] / v[1], kelvin, 0.05 * kelvin);
  // The smoke ring: particles.pvd holds the passive smoke, vortons.pvd the vortons.
  const auto smoke = scratch("run_smoke_ring");
  const CommandResult s = run("run " + std::string(CASCADE_SCENES) + "/vortex-smoke-ring.toml --steps 20 --out " + smoke.string());
  ASSERT_EQ(s.status, 0) << s.output;
  const Xml fire = parse_xml(slurp(smoke / "particles_000020.vtp"));
  ASSERT_TRUE(fire.ok) << fire.error;
  EXPECT_EQ(fire.values.at("age"), 5000u);  // the 0.1 s puff
  const Xml vortons = parse_xml(slurp(smoke / "vortons_000020.vtp"));
  ASSERT_TRUE(vortons.ok) << vortons.error;
  EXPECT_EQ(vortons.values.at("strength"), 512u);
  EXPECT_TRUE(std::filesystem::exists(smoke / "vortons.pvd"));
}

// `cascade render` and a scene's [render]: PNG pictures of the frames, clear errors.
TEST(Run, RenderTurnsFramesIntoPictures) {
  const auto dir = scratch("run_render");
  const std::string jelly = std::string(CASCADE_SCENES) + "/spring-mass-jelly.toml";
  CommandResult r = run("run " + jelly + " --steps 800 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "render" / "frame_000800.png")) << r.output;  // the scene's [render]
  r = run("render " + dir.string() + " --frames 0:1 --size 320x180");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"frame_000000.png", "frame_000400.png"}) {
    const std::string png = slurp(dir / "render" / f);
    ASSERT_GT(png.size(), 100u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG");
    EXPECT_EQ(static_cast<unsigned char>(png[19]), 320 % 256);  // width, low byte
  }
  EXPECT_NE(r.output.find("s per frame"), std::string::npos) << r.output;
  r = run("render " + dir.string() + " --frames last --surface --size 64x36");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string obj = slurp(dir / "render" / "surface_000800.obj");
  EXPECT_NE(obj.find("\nv "), std::string::npos);
  EXPECT_NE(obj.find("\nf "), std::string::npos);
  r = run("render " + dir.string() + " --frames 5:9");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("are not in the series of 3 frames"), std::string::npos) << r.output;
  r = run("render " + dir.string() + " --size big");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--size must be WxH"), std::string::npos) << r.output;
  r = run("render " + dir.string() + " --camera 1,2,3");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--camera must be"), std::string::npos) << r.output;
  r = run("render " + (dir / "nothing_here").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("particles.pvd: cannot open"), std::string::npos) << r.output;
}

TEST(Run, ModelScenesResumeFromACheckpointBitForBit) {
  for (const char* scene : {"spring-mass-jelly.toml", "sph-dam-break.toml", "fire-campfire.toml", "vortex-ring.toml",
                            "vortex-smoke-ring.toml"}) {
    const std::string path = std::string(CASCADE_SCENES) + "/" + scene;
    const auto whole = scratch(std::string("model_whole_") + scene), split = scratch(std::string("model_split_") + scene);
    ASSERT_EQ(run("run " + path + " --steps 300 --out " + whole.string()).status, 0);
    ASSERT_EQ(run("run " + path + " --steps 150 --out " + split.string()).status, 0);
    const CommandResult r = run("run " + path + " --steps 300 --out " + split.string() + " --resume " +
                                (split / "checkpoint_000150.bin").string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(slurp(whole / "checkpoint_000300.bin"), slurp(split / "checkpoint_000300.bin")) << scene;
  }
  // An SPH checkpoint is refused by a spring-mass scene.
  const auto split = scratch("model_split_spring-mass-jelly.toml");
  const CommandResult wrong = run("run " + std::string(CASCADE_SCENES) + "/spring-mass-jelly.toml --steps 400 --out " +
                                  split.string() + " --resume " +
                                  (scratch("model_split_sph-dam-break.toml") / "checkpoint_000150.bin").string());
  EXPECT_NE(wrong.status, 0);
  EXPECT_NE(wrong.output.find("not a Cascade checkpoint"), std::string::npos) << wrong.output;
}

TEST(Run, ModelScenesGiveTheSameStateOnAnyThreadCount) {
  // Every model, IISPH included (its stopping test sums the density error: in an order fixed by
  // the particles, not by the threads), on 1 and on 3 threads (uneven chunks): the same final
  // checkpoint, byte for byte.
  std::string dam = slurp(std::string(CASCADE_SCENES) + "/sph-dam-break.toml");
  dam.replace(dam.find("kind = \"sph\""), 12, "kind = \"sph\"\nsolver = \"iisph\"");
  dam.replace(dam.find("dt = 1e-4"), 9, "dt = 5e-4\nforce_dt = true");  // the implicit solver's step
  const auto iisph = write("iisph-dam-break.toml", dam);
  // (WCSPH and spring-mass have their own thread-count tests in tests/models.)
  for (const std::string& scene : {iisph.string(), std::string(CASCADE_SCENES) + "/fire-campfire.toml",
                                  std::string(CASCADE_SCENES) + "/vortex-ring.toml",
                                  std::string(CASCADE_SCENES) + "/vortex-smoke-ring.toml"}) {
    const std::string name = std::filesystem::path(scene).stem().string();
    const auto one = scratch("threads1_" + name), three = scratch("threads3_" + name);
    CommandResult r = run("run " + scene + " --steps 40 --threads 1 --out " + one.string());
    ASSERT_EQ(r.status, 0) << r.output;
    r = run("run " + scene + " --steps 40 --threads 3 --out " + three.string());
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string a = slurp(one / "checkpoint_000040.bin");
    ASSERT_FALSE(a.empty()) << name;
    EXPECT_TRUE(a == slurp(three / "checkpoint_000040.bin")) << name << ": the result depends on the thread count";
  }
}

TEST(Run, MeshScenesResumeFromACheckpointBitForBit) {
  const std::string cubes = std::string(CASCADE_SCENES) + "/cubes-on-plane.toml";
  const auto whole = scratch("mesh_whole"), split = scratch("mesh_split");
  ASSERT_EQ(run("run " + cubes + " --steps 600 --out " + whole.string()).status, 0);
  ASSERT_EQ(run("run " + cubes + " --steps 300 --out " + split.string()).status, 0);
  const CommandResult r = run("run " + cubes + " --steps 600 --out " + split.string() + " --resume " +
                              (split / "checkpoint_000300.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(whole / "checkpoint_000600.bin"), slurp(split / "checkpoint_000600.bin"));
  EXPECT_EQ(slurp(whole / "particles_000600.vtp"), slurp(split / "particles_000600.vtp"));
  // A sphere scene's checkpoint is refused by a mesh scene, and the other way round.
  const auto pile = scratch("mesh_pile");
  ASSERT_EQ(run("run " + kPile + " --steps 10 --out " + pile.string()).status, 0);
  const CommandResult wrong = run("run " + cubes + " --steps 20 --out " + split.string() + " --resume " +
                                  (pile / "checkpoint_000010.bin").string());
  EXPECT_NE(wrong.status, 0);
  EXPECT_NE(wrong.output.find("not a Cascade checkpoint"), std::string::npos) << wrong.output;
}

// Spheres with mesh bodies (a World): both groups' frames, a resume and a one-thread run that
// end in the same checkpoint bytes as the straight run; a mesh scene's checkpoint is refused.
TEST(Run, WorldScenesResumeBitForBitOnAnyThreadCount) {
  const std::string scene = std::string(CASCADE_SCENES) + "/spheres-on-cubes.toml";
  const auto whole = scratch("world_whole"), split = scratch("world_split"), one = scratch("world_one");
  // The beads first reach the cubes at about step 1500.
  ASSERT_EQ(run("run " + scene + " --steps 2000 --out " + whole.string()).status, 0);
  ASSERT_EQ(run("run " + scene + " --steps 2000 --threads 1 --out " + one.string()).status, 0);
  ASSERT_EQ(run("run " + scene + " --steps 1000 --out " + split.string()).status, 0);
  const CommandResult r = run("run " + scene + " --steps 2000 --out " + split.string() + " --resume " +
                              (split / "checkpoint_001000.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("sphere-body"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(whole / "checkpoint_002000.bin"), slurp(split / "checkpoint_002000.bin"));
  EXPECT_EQ(slurp(whole / "checkpoint_002000.bin"), slurp(one / "checkpoint_002000.bin"));
  EXPECT_EQ(slurp(whole / "bodies_002000.vtp"), slurp(split / "bodies_002000.vtp"));
  EXPECT_EQ(slurp(whole / "stats.csv"), slurp(split / "stats.csv"));
  EXPECT_TRUE(std::filesystem::exists(whole / "bodies.pvd"));
  const std::string cubes = std::string(CASCADE_SCENES) + "/cubes-on-plane.toml";
  const auto mesh = scratch("world_mesh");
  ASSERT_EQ(run("run " + cubes + " --steps 10 --out " + mesh.string()).status, 0);
  const CommandResult wrong = run("run " + scene + " --steps 20 --out " + split.string() + " --resume " +
                                  (mesh / "checkpoint_000010.bin").string());
  EXPECT_NE(wrong.status, 0);
  EXPECT_NE(wrong.output.find("not a Cascade checkpoint"), std::string::npos) << wrong.output;
}

// Spheres in water (scenes/stones-in-water.toml), marbles under a jelly
// (scenes/jelly-on-marbles.toml), smoke round boulders (scenes/smoke-past-boulders.toml) and a
// smoke ring meeting a ball (scenes/smoke-ring-meets-ball.toml), frames and checkpoints halfway: resumed from a
// checkpoint, on another thread count, a run ends in the same checkpoint bytes and frames as the
// one that went through; a sphere scene's checkpoint, or the other scene's, is refused.
TEST(Run, SpheresInAFluidResumeBitForBitOnAnyThreadCount) {
  std::map<std::string, std::filesystem::path> scenes;
  const std::pair<const char*, int> runs[] = {
      {"stones-in-water", 150}, {"jelly-on-marbles", 150}, {"smoke-past-boulders", 150}, {"smoke-ring-meets-ball", 20}};
  for (const auto& [scene_name, half] : runs) {
    const std::string name = scene_name, n = std::to_string(half), n2 = std::to_string(2 * half);
    std::ifstream in(std::string(CASCADE_SCENES) + "/" + name + ".toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    const std::size_t every = s.find("\nevery = ");
    ASSERT_NE(every, std::string::npos);
    s.replace(every, s.find('\n', every + 1) - every, "\nevery = " + n + "\ncheckpoint_every = " + n);
    if (const std::size_t old = s.find("\ncheckpoint_every = 5"); old != std::string::npos)
      s.erase(old, s.find('\n', old + 1) - old);
    if (const std::size_t old = s.find("\ncheckpoint_every = 2"); old != std::string::npos)
      s.erase(old, s.find('\n', old + 1) - old);
    scenes[name] = write(name + ".toml", s);
    const auto whole = scratch(name + "_whole"), split = scratch(name + "_split");
    ASSERT_EQ(run("run " + scenes[name].string() + " --steps " + n2 + " --out " + whole.string()).status, 0);
    ASSERT_EQ(run("run " + scenes[name].string() + " --steps " + n + " --threads 1 --out " + split.string()).status, 0);
    char checkpoint[32], frame[32];
    std::snprintf(checkpoint, sizeof checkpoint, "checkpoint_%06d.bin", half);
    const CommandResult r = run("run " + scenes[name].string() + " --steps " + n2 + " --out " + split.string() +
                                " --resume " + (split / checkpoint).string());
    ASSERT_EQ(r.status, 0) << r.output;
    std::snprintf(checkpoint, sizeof checkpoint, "checkpoint_%06d.bin", 2 * half);
    EXPECT_EQ(slurp(whole / checkpoint), slurp(split / checkpoint)) << name;
    for (const std::string group : {"fluid", "fire", "vortons"}) {
      std::snprintf(frame, sizeof frame, "_%06d.vtp", 2 * half);
      if (!std::filesystem::exists(whole / (group + ".pvd"))) continue;
      EXPECT_EQ(slurp(whole / (group + frame)), slurp(split / (group + frame))) << name << " " << group;
      EXPECT_EQ(slurp(whole / (group + ".pvd")), slurp(split / (group + ".pvd"))) << name << " " << group;
    }
    EXPECT_EQ(slurp(whole / "stats.csv"), slurp(split / "stats.csv")) << name;
  }
  const auto pile = scratch("fluid_pile");
  ASSERT_EQ(run("run " + std::string(CASCADE_SCENES) + "/settling_pile.toml --steps 10 --out " + pile.string()).status, 0);
  const auto out = scratch("fluid_wrong");
  CommandResult wrong = run("run " + scenes["stones-in-water"].string() + " --steps 20 --out " + out.string() +
                            " --resume " + (pile / "checkpoint_000010.bin").string());
  EXPECT_NE(wrong.status, 0);
  EXPECT_NE(wrong.output.find("not a Cascade checkpoint"), std::string::npos) << wrong.output;
  wrong = run("run " + scenes["stones-in-water"].string() + " --steps 400 --out " + out.string() + " --resume " +
              (scratch("jelly-on-marbles_split") / "checkpoint_000300.bin").string());
  EXPECT_NE(wrong.status, 0);
  EXPECT_NE(wrong.output.find("the checkpoint was written for a scene with"), std::string::npos) << wrong.output;
}

// The last row of a stats.csv by column name (a missing column fails the test and reads -1).
std::function<double(const std::string&)> last_stats_row(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line)) last = line;
  std::vector<std::string> names, values;
  for (std::stringstream h(header); std::getline(h, line, ',');) names.push_back(line);
  for (std::stringstream v(last); std::getline(v, line, ',');) values.push_back(line);
  EXPECT_EQ(names.size(), values.size()) << header;
  return [names, values, header](const std::string& n) {
    const auto at = std::find(names.begin(), names.end(), n);
    EXPECT_NE(at, names.end()) << n << " in " << header;
    const auto k = static_cast<std::size_t>(at - names.begin());
    return at == names.end() || k >= values.size() ? -1.0 : std::stod(values[k]);
  };
}

// Three beads on the floor of a drum that spins up from rest: they resume bit for bit on any
// thread count, and stats.csv carries the drum's force and torque, which the beads' friction
// makes turn against the drum's spin.
TEST(Run, ARotatingDrumResumesBitForBitAndReportsItsTorque) {
  const std::string scene = write("drum.toml", R"([simulation]
dt = 1e-5
steps = 2000
gravity = [0, 0, -9.81]
[domain]
min = [-0.06, -0.03, -0.06]
max = [0.06, 0.03, 0.06]
[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.25
restitution = 0.5
friction = 0.5
[[particles]]
radius = 0.002
material = "glass"
position = [0.001, -0.01, -0.0478]
[[particles]]
radius = 0.002
material = "glass"
position = [0.001, 0.0, -0.0478]
[[particles]]
radius = 0.002
material = "glass"
position = [0.001, 0.01, -0.0478]
[[walls]]
type = "mesh"
name = "drum"
file = ")" + std::string(CASCADE_SCENES) + R"(/meshes/drum.obj"
material = "glass"
motion = [{ time = 0, angular_velocity = [0, 0, 0] }, { time = 0.01, angular_velocity = [0, 3, 0] }]
[output]
every = 500
checkpoint_every = 1000
)");
  const auto whole = scratch("drum_whole"), split = scratch("drum_split"), one = scratch("drum_one");
  ASSERT_EQ(run("run " + scene + " --out " + whole.string()).status, 0);
  ASSERT_EQ(run("run " + scene + " --threads 1 --out " + one.string()).status, 0);
  ASSERT_EQ(run("run " + scene + " --steps 1000 --out " + split.string()).status, 0);
  const CommandResult r =
      run("run " + scene + " --out " + split.string() + " --resume " + (split / "checkpoint_001000.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(slurp(whole / "checkpoint_002000.bin") == slurp(split / "checkpoint_002000.bin"));
  EXPECT_TRUE(slurp(whole / "checkpoint_002000.bin") == slurp(one / "checkpoint_002000.bin"));
  EXPECT_TRUE(slurp(whole / "stats.csv") == slurp(split / "stats.csv"));
  EXPECT_TRUE(slurp(whole / "bodies_002000.vtp") == slurp(split / "bodies_002000.vtp"));
  // The last row: the drum carries the beads' weight (fz = -3 m g on it) and the friction that
  // drags them along turns against its spin (+y): a negative torque about y.
  const auto column = last_stats_row(whole / "stats.csv");
  const double weight = 3 * 2500 * 4.0 / 3.0 * 3.14159265358979 * 8e-9 * 9.81;
  EXPECT_NEAR(column("drum_fz"), -weight, 0.05 * weight);
  EXPECT_LT(column("drum_ty"), 0.0);
}

// Every row of a stats.csv, by column name.
std::vector<std::map<std::string, double>> stats_rows(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string header, line, cell;
  std::getline(in, header);
  std::vector<std::string> names;
  for (std::stringstream h(header); std::getline(h, cell, ',');) names.push_back(cell);
  std::vector<std::map<std::string, double>> rows;
  while (std::getline(in, line)) {
    std::map<std::string, double> row;
    std::size_t k = 0;
    for (std::stringstream v(line); std::getline(v, cell, ',') && k < names.size(); ++k) row[names[k]] = std::stod(cell);
    rows.push_back(row);
  }
  return rows;
}

// The energy ledger end to end ([output] energy): 150 beads settle in the closed drum of
// scenes/meshes/drum.obj, which then spins up to 4 rad/s and turns. Between the row where it
// starts and the last, the drum's work (drum_work) is the change of the beads' energy plus what
// their contacts dissipated (dissipated), within 1 %; the columns resume bit for bit. And mesh
// bodies alone.
TEST(Run, TheEnergyLedgerOfARotatingDrumBalances) {
  const std::string scene = write("ledger_drum.toml", R"([simulation]
dt = 1e-5
steps = 30000
gravity = [0, 0, -9.81]
[domain]
min = [-0.06, -0.03, -0.06]
max = [0.06, 0.03, 0.06]
[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.25
restitution = 0.5
friction = 0.5
rolling_friction = 0.02
[[generate]]
kind = "random"
material = "glass"
radius_min = 0.0018
radius_max = 0.0022
region_min = [-0.03, -0.02, -0.04]
region_max = [0.03, 0.02, -0.01]
count = 150
seed = 3
[[walls]]
type = "mesh"
name = "drum"
file = ")" + std::string(CASCADE_SCENES) + R"(/meshes/drum.obj"
material = "glass"
axis_point = [0, 0, 0]
motion = [{ time = 0, angular_velocity = [0, 0, 0] }, { time = 0.1, angular_velocity = [0, 0, 0] },
          { time = 0.15, angular_velocity = [0, 4, 0] }]
[output]
every = 10000
stats_every = 1000
checkpoint_every = 20000
energy = true
)");
  const auto whole = scratch("ledger_whole"), split = scratch("ledger_split");
  ASSERT_EQ(run("run " + scene + " --out " + whole.string()).status, 0);
  ASSERT_EQ(run("run " + scene + " --steps 20000 --out " + split.string()).status, 0);
  const CommandResult r =
      run("run " + scene + " --out " + split.string() + " --resume " + (split / "checkpoint_020000.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(slurp(whole / "stats.csv") == slurp(split / "stats.csv"));
  const auto rows = stats_rows(whole / "stats.csv");
  ASSERT_FALSE(rows.empty());
  const auto start = std::find_if(rows.begin(), rows.end(), [](const auto& row) { return row.at("step") == 10000; });
  ASSERT_NE(start, rows.end());
  const auto& end = rows.back();
  auto energy = [](const std::map<std::string, double>& row) {
    return row.at("kinetic") + row.at("rotational") + row.at("potential") + row.at("elastic");
  };
  EXPECT_EQ(start->at("drum_work"), 0.0) << "the drum stands still while the beads settle";
  const double work = end.at("drum_work") - start->at("drum_work");
  const double dissipated = end.at("dissipated") - start->at("dissipated");
  EXPECT_GT(dissipated, 0.5 * work) << "the turning drum must have tumbled the beads for the test to test anything";
  EXPECT_NEAR(energy(end) - energy(*start) + dissipated, work, 0.01 * work);

  // Mesh bodies alone (two granulates crashing, scenes/two-particles-crash.toml): the energy
  // they lose is what their contacts dissipated — the pair's stiffness is shared among a
  // contact's points by depth, so its spring is not quite conservative: within 3 %.
  std::string crash = slurp(std::string(CASCADE_SCENES) + "/two-particles-crash.toml");
  crash.replace(crash.find("[output]"), 8, "[output]\nenergy = true");
  const auto crashed = scratch("ledger_mesh");
  ASSERT_EQ(run("run " + write("ledger_mesh.toml", crash).string() + " --out " + crashed.string()).status, 0);
  const auto bodies = stats_rows(crashed / "stats.csv");
  ASSERT_GE(bodies.size(), 2u);
  const double lost = energy(bodies.front()) - energy(bodies.back());
  EXPECT_GT(lost, 0.3 * energy(bodies.front())) << "the crash must have dissipated for the test to test anything";
  EXPECT_NEAR(bodies.back().at("dissipated"), lost, 0.03 * lost);

  // Spheres poured onto cubes resting on a plane (scenes/spheres-on-cubes.toml, 0.2 s): every
  // contact kind of a world at once.
  std::string pour = slurp(std::string(CASCADE_SCENES) + "/spheres-on-cubes.toml");
  pour.replace(pour.find("[output]"), 8, "[output]\nenergy = true");
  const auto poured = scratch("ledger_world");
  ASSERT_EQ(run("run " + write("ledger_world.toml", pour).string() + " --steps 20000 --out " + poured.string()).status, 0);
  const auto world = stats_rows(poured / "stats.csv");
  ASSERT_GE(world.size(), 2u);
  const double spent = energy(world.front()) - energy(world.back());
  EXPECT_GT(spent, 0.05) << "the spheres must have fallen and come to rest (0.2 J) for the test to test anything";
  EXPECT_NEAR(world.back().at("dissipated"), spent, 0.015 * spent);
}

// Spheres inserted at a rate (by number and by mass, a sieve curve) fall into an outlet: the
// run resumes bit for bit from a checkpoint between batches, and on one thread gives the same
// bits; stats.csv counts what came in and what left.
TEST(Run, InsertionAndAnOutletResumeBitForBitAndAreCounted) {
  const std::string scene = write("flow.toml", R"([simulation]
dt = 1e-5
steps = 6000
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, -0.05]
max = [0.05, 0.05, 0.1]
[[materials]]
name = "glass"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.25
restitution = 0.5
friction = 0.5
[[materials]]
name = "steel"
density = 7800
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
[[insert]]
name = "feed"
material = "glass"
radius_min = 0.0015
radius_max = 0.002
region_min = [0.005, 0.005, 0.0]
region_max = [0.045, 0.045, 0.05]
rate = 5000
stop = 0.04
velocity = [0, 0, -2]
velocity_spread = 0.1
every = 500
[[insert]]
name = "heavy"
material = "steel"
psd = [[0.003, 0.0], [0.004, 0.5], [0.005, 1.0]]
cylinder = { base = [0.025, 0.025, 0.06], axis = [0, 0, 1], radius = 0.015, length = 0.02 }
mass_rate = 0.05
[[remove]]
name = "outlet"
region_min = [0, 0, -0.05]
region_max = [0.05, 0.05, -0.01]
[[walls]]
type = "box"
min = [0, 0, -0.05]
max = [0.05, 0.05, 0.1]
[output]
every = 1000
stats_every = 250
checkpoint_every = 3000
)");
  const auto whole = scratch("flow_whole"), split = scratch("flow_split"), one = scratch("flow_one");
  CommandResult r = run("run " + scene + " --out " + whole.string());
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(run("run " + scene + " --threads 1 --out " + one.string()).status, 0);
  ASSERT_EQ(run("run " + scene + " --steps 3000 --out " + split.string()).status, 0);
  r = run("run " + scene + " --out " + split.string() + " --resume " + (split / "checkpoint_003000.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(slurp(whole / "checkpoint_006000.bin") == slurp(split / "checkpoint_006000.bin"));
  EXPECT_TRUE(slurp(whole / "checkpoint_006000.bin") == slurp(one / "checkpoint_006000.bin"));
  EXPECT_TRUE(slurp(whole / "stats.csv") == slurp(split / "stats.csv"));
  // stats_every = 250: a row every 250 steps (the frames' steps among them), each once.
  std::ifstream rows(whole / "stats.csv");
  std::vector<long> steps;
  for (std::string line; std::getline(rows, line);)
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0]))) steps.push_back(std::stol(line));
  ASSERT_EQ(steps.size(), 25u);
  for (std::size_t k = 0; k < steps.size(); ++k) EXPECT_EQ(steps[k], 250 * static_cast<long>(k));
  int frames = 0;
  for (const auto& f : std::filesystem::directory_iterator(whole))
    frames += f.path().filename().string().starts_with("particles_") ? 1 : 0;
  EXPECT_EQ(frames, 7) << "frames every 1000 steps only (0 ... 6000)";
  const auto column = last_stats_row(whole / "stats.csv");
  EXPECT_EQ(column("feed_inserted"), 200.0);  // 5000/s for 0.04 s
  EXPECT_GT(column("heavy_inserted"), 5.0);
  EXPECT_GT(column("outlet_count"), 0.0);
  EXPECT_GT(column("outlet_mass_glass"), 0.0);
  // Without insertion a checkpoint of another particle count is another scene's.
  const auto pile = scratch("flow_pile");
  ASSERT_EQ(run("run " + kPile + " --steps 10 --out " + pile.string()).status, 0);
  std::string fewer = slurp(kPile);
  fewer.replace(fewer.find("count = 400"), 11, "count = 300");
  const std::string fewer_scene = write("fewer.toml", fewer);
  const CommandResult wrong = run("run " + fewer_scene + " --steps 20 --out " + scratch("flow_wrong").string() +
                                  " --resume " + (pile / "checkpoint_000010.bin").string());
  EXPECT_NE(wrong.status, 0);
  EXPECT_NE(wrong.output.find("particles, the scene"), std::string::npos) << wrong.output;
}

// A staged run: beads rest on a floor; a catch plane below is put in, the floor taken out (the
// beads fall), gravity doubled and friction changed, a checkpoint written by an event; the run
// resumed from that checkpoint ends with the same bits, and the floor is gone for it too.
TEST(Run, EventsStageARunAndResumeBitForBit) {
  const std::string scene = write("staged.toml", R"([simulation]
dt = 1e-5
steps = 800
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, -0.1]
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
spacing = 0.005
region_min = [0.01, 0.01, 0.0]
region_max = [0.09, 0.09, 0.0041]
[[walls]]
type = "plane"
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 1]
[[walls]]
type = "plane"
name = "catch"
point = [0, 0, -0.05]
normal = [0, 0, 1]
active = false
[[events]]
time = 0.001
action = "add_wall"
wall = "catch"
[[events]]
step = 300
action = "remove_wall"
wall = "floor"
[[events]]
step = 300
action = "checkpoint"
[[events]]
time = 0.005
action = "gravity"
gravity = [0, 0, -19.62]
[[events]]
time = 0.005
action = "material"
material = "glass"
friction = 0.2
[output]
every = 100
)");
  const auto whole = scratch("staged_whole"), split = scratch("staged_split");
  CommandResult r = run("run " + scene + " --out " + whole.string());
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(whole / "checkpoint_000300.bin")) << "the event's checkpoint";
  ASSERT_EQ(run("run " + scene + " --steps 300 --out " + split.string()).status, 0);
  r = run("run " + scene + " --out " + split.string() + " --resume " + (whole / "checkpoint_000300.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(slurp(whole / "checkpoint_000800.bin") == slurp(split / "checkpoint_000800.bin"));
  EXPECT_TRUE(slurp(whole / "stats.csv") == slurp(split / "stats.csv"));
  // On the floor until step 300 (every bead touches it), falling freely after.
  std::ifstream in(whole / "stats.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream h(line); std::getline(h, line, ',');) names.push_back(line);
  const auto floor_fz = std::find(names.begin(), names.end(), "floor_fz");
  ASSERT_NE(floor_fz, names.end()) << "a named plane's load columns";
  std::map<long, long> contacts;
  std::map<long, double> load;
  while (std::getline(in, line)) {
    std::vector<std::string> v;
    for (std::stringstream row(line); std::getline(row, line, ',');) v.push_back(line);
    contacts[std::stol(v[0])] = std::stol(v[6]);
    load[std::stol(v[0])] = std::stod(v[static_cast<std::size_t>(floor_fz - names.begin())]);
  }
  EXPECT_GT(contacts[200], 200);
  EXPECT_EQ(contacts[800], 0);
  EXPECT_LT(load[200], 0.0) << "the beads press the floor down";
  EXPECT_EQ(load[800], 0.0) << "the floor is gone";
  const auto bad = write("bad_event.toml", slurp(scene) + "[[events]]\ntime = 0.1\naction = \"remove_wall\"\nwall = \"roof\"\n");
  const std::string e = run("run " + bad.string()).output;
  EXPECT_NE(e.find("no wall named 'roof' (the walls: floor, catch)"), std::string::npos) << e;
}

TEST(Run, ResumingFromACheckpointGivesTheSameTrajectoryBitForBit) {
  const auto a = scratch("resume_a"), b = scratch("resume_b");
  CommandResult r = run("run " + kPile + " --steps 4000 --out " + a.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("run " + kPile + " --steps 4000 --out " + b.string() + " --resume " + (a / "checkpoint_002000.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string final_a = slurp(a / "checkpoint_004000.bin"), final_b = slurp(b / "checkpoint_004000.bin");
  ASSERT_FALSE(final_a.empty());
  EXPECT_TRUE(final_a == final_b) << "the resumed run ended in a different state";
  EXPECT_EQ(slurp(a / "particles_004000.vtp"), slurp(b / "particles_004000.vtp"));
  // Without the scene file: the scene the run recorded beside its output.
  const auto c = scratch("resume_c");
  EXPECT_EQ(slurp(a / "cascade_scene.toml").find("# cascade: the scene of this run"), 0u);
  r = run("run --steps 4000 --out " + c.string() + " --resume " + (a / "checkpoint_002000.bin").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(slurp(c / "checkpoint_004000.bin") == final_a) << "resumed from the recorded scene: another state";
  r = run("run --steps 3000 --resume " + (a / "checkpoint_002000.bin").string());  // on in a/ itself
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(a / "checkpoint_003000.bin")) << r.output;
}

TEST(Run, OneAndTwoThreadsGiveTheSameFinalState) {
  const auto one = scratch("threads_1"), two = scratch("threads_2");
  ASSERT_EQ(run("run " + kPile + " --steps 3000 --threads 1 --out " + one.string()).status, 0);
  ASSERT_EQ(run("run " + kPile + " --steps 3000 --threads 2 --out " + two.string()).status, 0);
  const std::string s1 = slurp(one / "checkpoint_003000.bin");
  ASSERT_FALSE(s1.empty());
  EXPECT_TRUE(s1 == slurp(two / "checkpoint_003000.bin")) << "results depend on the thread count";
}

TEST(Run, TheMultilevelBroadPhaseGivesTheSameResultBitForBit) {
  // The settling pile (radii 1.5-2.5 mm) through both broad phases: the neighbour lists are
  // the same sets in the same order, so the states are identical.
  const std::string pile = slurp(kPile);
  const auto uniform = write("pile_uniform.toml", pile + "\n[broadphase]\nkind = \"uniform\"\n");
  const auto multi = write("pile_multilevel.toml", pile + "\n[broadphase]\nkind = \"multilevel\"\nratio = 1.2\n");
  const auto a = scratch("bp_uniform"), b = scratch("bp_multilevel");
  ASSERT_EQ(run("run " + uniform.string() + " --steps 3000 --out " + a.string()).status, 0);
  const CommandResult r = run("run " + multi.string() + " --steps 3000 --out " + b.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string s1 = slurp(a / "checkpoint_003000.bin");
  ASSERT_FALSE(s1.empty());
  EXPECT_TRUE(s1 == slurp(b / "checkpoint_003000.bin")) << "the broad phases disagree";
}

TEST(Run, BadCheckpointsAreRefused) {
  const auto dir = scratch("bad_ckpt");
  ASSERT_EQ(run("run " + kPile + " --steps 10 --out " + dir.string()).status, 0);
  const std::string good = slurp(dir / "checkpoint_000010.bin");
  write("truncated.bin", good.substr(0, good.size() / 2));
  CommandResult r = run("run " + kPile + " --out " + dir.string() + " --resume " + scratch("truncated.bin").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("truncated checkpoint"), std::string::npos) << r.output;
  write("foreign.bin", "this is not a checkpoint at all");
  r = run("run " + kPile + " --out " + dir.string() + " --resume " + scratch("foreign.bin").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("not a Cascade checkpoint"), std::string::npos) << r.output;
}

TEST(Run, WrongButRunnableScenesAreStoppedOrWarnedAbout) {
  const std::string head = R"([simulation]
dt = 1e-5
steps = 10
gravity = [0, 0, -9.81]
[domain]
min = [-1, -1, -1]
max = [2, 2, 2]
[[materials]]
name = "aluminium"
density = 2700
youngs_modulus = YOUNG
poisson_ratio = 0.3
restitution = 0.5
[[walls]]
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
)";
  auto scene = [&](const std::string& young, const std::string& region) {
    std::string t = head;
    t.replace(t.find("YOUNG"), 5, young);
    return t + "[[generate]]\nkind = \"lattice\"\nmaterial = \"aluminium\"\nradius = 0.05\nspacing = 0.2\n" + region;
  };
  // Generated in a region larger than the wall box: stopped before the first step, naming
  // the particle and the wall (it used to be launched at tens of m/s).
  const auto outside = write("outside.toml", scene("7e10", "region_min = [-0.5, 0, 0]\nregion_max = [1, 1, 1]\n"));
  CommandResult r = run("run " + outside.string() + " --out " + scratch("outside_out").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("outside.toml: particle 0: its centre (-0.45, 0.05, 0.05) is 0.45 m behind wall at line 14 x-min"),
            std::string::npos) << r.output;
  // Aluminium of 70 Pa instead of 70 GPa: it runs, with a warning that gives the number.
  const auto soft = write("soft.toml", scene("70", "region_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n"));
  r = run("run " + soft.string() + " --out " + scratch("soft_out").string() + " --steps 1");
  EXPECT_NE(r.output.find("warning: particle 0 would sink"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("youngs_modulus"), std::string::npos) << r.output;
  r = run("run " + write("hard.toml", scene("7e10", "region_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n")).string() +
          " --out " + scratch("hard_out").string() + " --steps 1");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("would sink"), std::string::npos) << r.output;
}

TEST(Run, SceneErrorsAndBlowUpsAreReportedClearly) {
  const auto bad = write("bad.toml", "[simulation]\ndt = 1e-5\nsteps = 10\nbogus = 1\n");
  CommandResult r = run("run " + bad.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad.toml:4: [simulation]: unknown key 'bogus'"), std::string::npos) << r.output;

  // Two stiff spheres driven into each other with a forced, far too large time step.
  const auto boom = write("boom.toml", R"([simulation]
dt = 1e-3
steps = 100
force_dt = true
max_speed = 100
[domain]
min = [-1, -1, -1]
max = [1, 1, 1]
[[materials]]
name = "steel"
density = 7800
youngs_modulus = 2e11
poisson_ratio = 0.3
restitution = 0.9
[[particles]]
material = "steel"
radius = 0.01
position = [-0.0105, 0, 0]
velocity = [1, 0, 0]
[[particles]]
material = "steel"
radius = 0.01
position = [0.0105, 0, 0]
velocity = [-1, 0, 0]
)");
  r = run("run " + boom.string() + " --out " + scratch("boom_out").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("blew up"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("particle "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("checkpoint_"), std::string::npos) << r.output;
}

}  // namespace

// [simulation] device = "gpu" (or --device gpu) on a machine or build that cannot step on a GPU:
// every kind of scene stops before it writes anything, naming the scene and why (docs/gpu.md);
// --device cpu runs it; a value that is neither names the file and line.
// A GPU run's whole path — the backend set up by the run, uploads and rebuilds, the outputs, the
// checkpoints — on the device emulated on the host (CASCADE_GPU=host, gpu/host_emulation.hpp): the
// same files as the CPU run, byte for byte, and a checkpoint of either resumes on the other.
TEST(Run, AGpuRunWritesTheCpuRunsFilesAndResumesOnEither) {
  struct Emulated {  // CASCADE_GPU=host for the runs this test starts, and only for them
    Emulated() { setenv("CASCADE_GPU", "host", 1); }
    ~Emulated() { unsetenv("CASCADE_GPU"); }
  } emulated;
  // The pour again with the energy ledger (its dissipated column summed from the device's terms).
  std::string ledger = slurp(std::string(CASCADE_SCENES) + "/pour.toml");
  ledger.insert(ledger.find("[output]\n") + 9, "energy = true\n");
  const std::string ledger_scene = write("pour-with-energy.toml", ledger).string();
  for (const std::string name : {"pour", "spring-mass-jelly", "pour-with-energy", "sph-dam-break", "fire-campfire"}) {
    SCOPED_TRACE(name);
    const std::string scene = name == "pour-with-energy" ? ledger_scene : std::string(CASCADE_SCENES) + "/" + name + ".toml";
    const auto cpu = scratch(std::string("dev-cpu-") + name), gpu = scratch(std::string("dev-gpu-") + name);
    std::filesystem::remove_all(cpu), std::filesystem::remove_all(gpu);
    // (The dam break's 6,400 particles with 100 neighbours each, the campfire's 30,000: fewer steps
    // in the emulation; two frames and eight.)
    const int steps = name == "sph-dam-break" ? 100 : name == "fire-campfire" ? 160 : 400;
    const auto checkpoint = [](int step) {
      char file[32];
      std::snprintf(file, sizeof file, "checkpoint_%06d.bin", step);
      return std::string(file);
    };
    const std::string all = " --steps " + std::to_string(steps), half = " --steps " + std::to_string(steps / 2);
    const CommandResult a = run("run " + scene + all + " --device cpu --out " + cpu.string());
    ASSERT_EQ(a.status, 0) << a.output;
    const CommandResult b = run("run " + scene + all + " --device gpu --out " + gpu.string());
    ASSERT_EQ(b.status, 0) << b.output;
    EXPECT_NE(b.output.find("cascade run: steps on the GPU: host emulation"), std::string::npos) << b.output;
    EXPECT_EQ(a.output.find("steps on the GPU"), std::string::npos) << a.output;
    std::size_t files = 0;
    for (const auto& f : std::filesystem::recursive_directory_iterator(cpu)) {
      if (!f.is_regular_file()) continue;
      ++files;
      const auto twin = gpu / std::filesystem::relative(f.path(), cpu);
      ASSERT_TRUE(std::filesystem::exists(twin)) << twin;
      EXPECT_TRUE(slurp(f.path()) == slurp(twin)) << f.path() << " differs from " << twin;
    }
    EXPECT_GT(files, 5u);
    if (name == "pour-with-energy") {
      EXPECT_NE(slurp(cpu / "stats.csv").find("dissipated"), std::string::npos);
    }
    // Halfway on one, the rest on the other, each way: the whole run's last checkpoint.
    for (const auto& [first, then] : {std::pair{"gpu", "cpu"}, std::pair{"cpu", "gpu"}}) {
      const auto split = scratch(std::string("dev-split-") + first + "-" + name);
      std::filesystem::remove_all(split);
      ASSERT_EQ(run("run " + scene + half + " --device " + first + " --out " + split.string()).status, 0);
      const CommandResult r = run("run " + scene + all + " --device " + then + " --out " + split.string() + " --resume " +
                                  (split / checkpoint(steps / 2)).string());
      ASSERT_EQ(r.status, 0) << r.output;
      EXPECT_TRUE(slurp(cpu / checkpoint(steps)) == slurp(split / checkpoint(steps))) << first << " then " << then;
    }
  }
  // Any other value of the variable is refused by a run that asks for the GPU, naming it.
  setenv("CASCADE_GPU", "cuda", 1);
  const CommandResult bad = run("run --device gpu --steps 2 --out " + scratch("dev-bad-env").string());
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("device = \"gpu\": the environment variable CASCADE_GPU is \"cuda\""), std::string::npos)
      << bad.output;
}

TEST(Run, AGpuRunThatCannotHaveAGpuStopsSayingWhy) {
  for (const char* name : {"pour", "cubes-on-plane", "fire-campfire", "sph-dam-break", "spring-mass-jelly", "vortex-ring"}) {
    SCOPED_TRACE(name);
    std::string text = slurp(std::filesystem::path(CASCADE_SCENES) / (std::string(name) + ".toml"));
    const std::size_t at = text.find("[simulation]\n");
    ASSERT_NE(at, std::string::npos);
    text.insert(at + 13, "device = \"gpu\"\n");
    const auto scene = write(std::string("gpu-") + name + ".toml", text);
    const auto out = scratch(std::string("gpu-") + name);
    std::filesystem::remove_all(out);
    const CommandResult r = run("run " + scene.string() + " --out " + out.string() + " --steps 2");
    // A sphere, spring-mass or SPH scene runs on a usable device (the GPU backend steps those); the others stop.
    const bool steps_on_gpu = std::string(name) == "pour" || std::string(name) == "spring-mass-jelly" ||
                              std::string(name) == "sph-dam-break" || std::string(name) == "fire-campfire";
    if (std::string why; steps_on_gpu && cascade::gpu::usable_devices(why) > 0) {
      EXPECT_EQ(r.status, 0) << r.output;
      continue;
    }
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find(scene.string() + ": device = \"gpu\": "), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << "a run that could not start wrote " << out;
    const CommandResult on_cpu = run("run " + scene.string() + " --out " + out.string() + " --steps 2 --device cpu");
    EXPECT_EQ(on_cpu.status, 0) << on_cpu.output;
  }
  // What the backend does not step is said on any machine: another kind of scene.
  for (const auto& [name, insert, reason] :
       {std::tuple{"vortex-ring", "", "the GPU backend steps sphere DEM, spring-mass, SPH and fire scenes only so far"},
        std::tuple{"sph-dam-break", "solver = \"iisph\"\n",
                   "the GPU backend runs SPH's weakly compressible solver (this scene has solver = \"iisph\""}}) {
    std::string text = slurp(std::filesystem::path(CASCADE_SCENES) / (std::string(name) + ".toml"));
    text.insert(text.find("[simulation]\n") + 13, "device = \"gpu\"\n");
    if (*insert) text.insert(text.find("[model]\n") + 8, insert);
    const auto scene = write(std::string("gpu-why-") + name + ".toml", text);
    const CommandResult r = run("run " + scene.string() + " --steps 2 --out " + scratch("gpu-why").string());
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find(scene.string() + ": device = \"gpu\": " + reason), std::string::npos) << r.output;
  }
  const CommandResult flag = run("run --device gpu --steps 2 --out " + scratch("gpu-default").string());
  EXPECT_NE(flag.output.find("built-in default scene: device = \"gpu\": "), std::string::npos) << flag.output;
  std::string text = slurp(std::filesystem::path(CASCADE_SCENES) / "pour.toml");
  text.insert(text.find("[simulation]\n") + 13, "device = \"cuda\"\n");
  const auto bad = write("gpu-bad-value.toml", text);
  const CommandResult r = run("run " + bad.string() + " --steps 2");
  EXPECT_NE(r.status, 0);
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + text.find("device"), '\n'));
  EXPECT_NE(r.output.find(bad.string() + ":" + std::to_string(line) + ": [simulation]: device \"cuda\" is not one of: cpu, gpu"),
            std::string::npos)
      << r.output;
}
