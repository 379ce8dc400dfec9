#include "cascade/io/dem_output.hpp"

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <vector>

#include "cascade/core/atomic_file.hpp"
#include "cascade/core/error.hpp"
#include "cascade/io/frame_reader.hpp"
#include "output_files.hpp"

namespace cascade {

using namespace io_detail;

namespace {

// The arrays of a particle frame, in file order (a .pvtp index declares them again).
struct FrameArray {
  const char* type;
  const char* name;
  int components;
};
constexpr std::array<FrameArray, 6> kParticleFrameArrays = {{{"UInt32", "id", 1},
                                                             {"Float64", "radius", 1},
                                                             {"Float64", "velocity", 3},
                                                             {"Float64", "angular_velocity", 3},
                                                             {"Float64", "force", 3},
                                                             {"Int32", "material", 1}}};

void write_particles_to(const std::string& path, const DemSystem::State& state, const ContactFields* fields) {
  const Particles& p = state.particles;
  const std::size_t n = p.size();
  AtomicFile file(path);
  std::FILE* f = file.get();
  std::fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
  std::fprintf(f, "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"0\" "
                  "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", n, n);
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  std::fputs("      <Points>\n", f);
  data_array(f, "Float64", "position", 3, n, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.17g ", pos[c][i]); });
  std::fputs("      </Points>\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n", f);
  data_array(f, "UInt32", "id", 1, n, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%u ", p.id[i]); });
  data_array(f, "Float64", "radius", 1, n, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%.9g ", p.radius[i]); });
  const double* v[3] = {p.vx.data(), p.vy.data(), p.vz.data()};
  const double* w[3] = {p.wx.data(), p.wy.data(), p.wz.data()};
  data_array(f, "Float64", "velocity", 3, n, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.9g ", v[c][i]); });
  data_array(f, "Float64", "angular_velocity", 3, n, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.9g ", w[c][i]); });
  data_array(f, "Float64", "force", 3, n, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.9g ", state.force(i)[c]); });
  data_array(f, "Int32", "material", 1, n, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%d ", p.material[i]); });
  if (fields) {
    data_array(f, "Float64", "stress", 9, n, [&](std::FILE* o, std::size_t i, int c) {
      std::fprintf(o, "%.9g ", fields->stress[i][static_cast<std::size_t>(c)]);
    });
    data_array(f, "UInt32", "coordination", 1, n, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%u ", fields->coordination[i]); });
  }
  std::fputs("      </PointData>\n      <Verts>\n", f);
  data_array(f, "Int64", "connectivity", 1, n, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%zu ", i); });
  data_array(f, "Int64", "offsets", 1, n, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%zu ", i + 1); });
  std::fputs("      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n", f);
  file.commit();
}

std::string piece_name(std::uint64_t step, int piece) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "pieces/particles_%06" PRIu64 "_p%d.vtp", step, piece);
  return buf;
}

}  // namespace

std::string write_particles_vtp(const std::string& dir, const DemSystem::State& state, const ContactFields* fields) {
  const std::string name = frame_name(state.step);
  write_particles_to(dir + "/" + name, state, fields);
  return name;
}

void write_particles_piece(const std::string& dir, const DemSystem::State& state, int piece) {
  std::error_code ec;
  std::filesystem::create_directories(dir + "/pieces", ec);
  if (ec) throw Error(dir + "/pieces: cannot create the folder of the frames' pieces (" + ec.message() + ")");
  write_particles_to(dir + "/" + piece_name(state.step, piece), state, nullptr);
}

std::string write_particles_pvtp(const std::string& dir, std::uint64_t step, int pieces) {
  char name[96];
  std::snprintf(name, sizeof name, "particles_%06" PRIu64 ".pvtp", step);
  AtomicFile file(dir + "/" + name);
  std::FILE* f = file.get();
  std::fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             "  <PPolyData GhostLevel=\"0\">\n    <PPoints>\n"
             "      <PDataArray type=\"Float64\" Name=\"position\" NumberOfComponents=\"3\"/>\n    </PPoints>\n"
             "    <PPointData Scalars=\"radius\" Vectors=\"velocity\">\n", f);
  for (const FrameArray& a : kParticleFrameArrays)
    std::fprintf(f, "      <PDataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\"/>\n", a.type, a.name, a.components);
  std::fputs("    </PPointData>\n", f);
  for (int k = 0; k < pieces; ++k) std::fprintf(f, "    <Piece Source=\"%s\"/>\n", piece_name(step, k).c_str());
  std::fputs("  </PPolyData>\n</VTKFile>\n", f);
  file.commit();
  return name;
}

std::string write_mesh_particles_vtp(const std::string& dir, const MeshSystem& sys, const char* prefix) {
  const RigidBodies& b = sys.bodies();
  const auto& shapes = sys.shapes();
  std::size_t nv = 0, nt = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!sys.active(i)) continue;  // a wall taken out
    nv += shapes[static_cast<std::size_t>(b.shape[i])].mesh.vertices.size();
    nt += shapes[static_cast<std::size_t>(b.shape[i])].mesh.triangles.size();
  }
  // Flattened: vertices and velocities of all bodies, triangles with global vertex indices.
  std::vector<Vec3> pos, vel;
  std::vector<std::array<std::size_t, 3>> tris;
  std::vector<std::uint32_t> cell_id;
  std::vector<std::int32_t> cell_material, cell_fixed;
  pos.reserve(nv), vel.reserve(nv), tris.reserve(nt);
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!sys.active(i)) continue;
    const MeshShape& sh = shapes[static_cast<std::size_t>(b.shape[i])];
    const std::size_t base = pos.size();
    const Vec3 w = sys.angular_velocity(i);
    for (std::size_t k = 0; k < sh.mesh.vertices.size(); ++k) {
      const Vec3 x = sys.world_vertex(i, k);
      const double r[3] = {x[0] - b.x[i], x[1] - b.y[i], x[2] - b.z[i]};
      pos.push_back(x);
      vel.push_back({b.vx[i] + w[1] * r[2] - w[2] * r[1], b.vy[i] + w[2] * r[0] - w[0] * r[2],
                     b.vz[i] + w[0] * r[1] - w[1] * r[0]});
    }
    for (const auto& t : sh.mesh.triangles) {
      tris.push_back({base + t[0], base + t[1], base + t[2]});
      cell_id.push_back(b.id[i]);
      cell_material.push_back(b.material[i]);
      cell_fixed.push_back(b.inv_mass[i] > 0 ? 0 : 1);
    }
  }
  const std::string name = frame_name(sys.step_count(), prefix);
  AtomicFile file(dir + "/" + name);
  std::FILE* f = file.get();
  std::fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
  std::fprintf(f, "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
                  "NumberOfStrips=\"0\" NumberOfPolys=\"%zu\">\n      <Points>\n", nv, nt);
  data_array(f, "Float64", "position", 3, nv, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.17g ", pos[i][c]); });
  std::fputs("      </Points>\n      <PointData Vectors=\"velocity\">\n", f);
  data_array(f, "Float64", "velocity", 3, nv, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.9g ", vel[i][c]); });
  std::fputs("      </PointData>\n      <CellData Scalars=\"id\">\n", f);
  data_array(f, "UInt32", "id", 1, nt, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%u ", cell_id[i]); });
  data_array(f, "Int32", "material", 1, nt, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%d ", cell_material[i]); });
  data_array(f, "Int32", "fixed", 1, nt, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%d ", cell_fixed[i]); });
  std::fputs("      </CellData>\n      <Polys>\n", f);
  // One component: VTK reads connectivity as a flat list cut by the offsets (a connectivity
  // of 3 components is refused by vtkXMLPolyDataReader, and ParaView shows nothing).
  data_array(f, "Int64", "connectivity", 1, 3 * nt, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%zu ", tris[i / 3][i % 3]); });
  data_array(f, "Int64", "offsets", 1, nt, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%zu ", 3 * (i + 1)); });
  std::fputs("      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n", f);
  file.commit();
  return name;
}

void write_walls_vtp(const std::string& dir, const DemSettings& s) { write_walls_vtp(dir, s.walls, s.domain); }

void write_walls_vtp(const std::string& dir, const std::vector<Wall>& walls, const Box& domain) {
  struct {
    const std::vector<Wall>& walls;
    const Box& domain;
  } s{walls, domain};
  const std::string path = dir + "/walls.vtp";
  // Each plane as a square centred on the projection of the domain centre, as wide as the
  // domain's diagonal.
  double centre[3], half = 0.0;
  for (int a = 0; a < 3; ++a) {
    centre[a] = 0.5 * (s.domain.min[a] + s.domain.max[a]);
    half += std::pow(s.domain.max[a] - s.domain.min[a], 2);
  }
  half = 0.5 * std::sqrt(half);
  std::vector<std::array<double, 3>> corners;
  for (const Wall& w : s.walls) {
    const double* n = w.normal.data();
    double c[3];
    const double dist = (centre[0] - w.point[0]) * n[0] + (centre[1] - w.point[1]) * n[1] + (centre[2] - w.point[2]) * n[2];
    for (int a = 0; a < 3; ++a) c[a] = centre[a] - dist * n[a];
    // Two unit vectors spanning the plane.
    double u[3] = {0, 0, 0};
    u[std::fabs(n[0]) < 0.9 ? 0 : 1] = 1.0;
    double t[3] = {u[1] * n[2] - u[2] * n[1], u[2] * n[0] - u[0] * n[2], u[0] * n[1] - u[1] * n[0]};
    const double tl = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (double& x : t) x /= tl;
    const double b[3] = {n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]};
    const int signs[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (const auto& sg : signs)
      corners.push_back({c[0] + half * (sg[0] * t[0] + sg[1] * b[0]), c[1] + half * (sg[0] * t[1] + sg[1] * b[1]),
                         c[2] + half * (sg[0] * t[2] + sg[1] * b[2])});
  }
  const std::size_t np = corners.size(), nq = s.walls.size();
  AtomicFile file(path);
  std::FILE* f = file.get();
  std::fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
  std::fprintf(f, "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
                  "NumberOfStrips=\"0\" NumberOfPolys=\"%zu\">\n      <Points>\n", np, nq);
  data_array(f, "Float64", "position", 3, np, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.17g ", corners[i][c]); });
  std::fputs("      </Points>\n      <CellData>\n", f);
  data_array(f, "Int32", "material", 1, nq, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%d ", s.walls[i].material); });
  std::fputs("      </CellData>\n      <Polys>\n", f);
  data_array(f, "Int64", "connectivity", 1, 4 * nq, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%zu ", i); });
  data_array(f, "Int64", "offsets", 1, nq, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%zu ", 4 * (i + 1)); });
  std::fputs("      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n", f);
  file.commit();
}

namespace {

// The step a frame's file name ends in ("particles_001200.vtp" → 1200).
std::uint64_t step_of_frame(const std::string& file) {
  const auto dot = file.rfind('.');
  const auto under = file.rfind('_', dot);
  if (dot == std::string::npos || under == std::string::npos) return 0;
  return std::strtoull(file.c_str() + under + 1, nullptr, 10);
}

}  // namespace

void PvdSeries::continue_from(std::uint64_t step) {
  const std::string path = dir_ + "/" + name_;
  frames_.clear();
  if (!std::filesystem::exists(path)) return;
  for (auto& frame : read_pvd(path))
    if (step_of_frame(frame.second) <= step) frames_.push_back(std::move(frame));
  write();
}

void PvdSeries::add(double time, const std::string& file) {
  frames_.emplace_back(time, file);
  write();
}

void PvdSeries::write() const {
  AtomicFile series(dir_ + "/" + name_);
  std::FILE* f = series.get();
  std::fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n", f);
  for (const auto& [t, name] : frames_)
    std::fprintf(f, "    <DataSet timestep=\"%.17g\" group=\"\" part=\"0\" file=\"%s\"/>\n", t, name.c_str());
  std::fputs("  </Collection>\n</VTKFile>\n", f);
  series.commit();
}


void prune_checkpoints(const std::string& dir, std::uint64_t keep, const std::string& just_written) {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> found;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    constexpr std::string_view kStem = "checkpoint_", kExt = ".bin";
    if (name.size() <= kStem.size() + kExt.size() || name.compare(0, kStem.size(), kStem) != 0 ||
        name.compare(name.size() - kExt.size(), kExt.size(), kExt) != 0)
      continue;
    const std::string digits = name.substr(kStem.size(), name.size() - kStem.size() - kExt.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos) continue;
    found.emplace_back(std::strtoull(digits.c_str(), nullptr, 10), e.path());
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t k = keep; k < found.size(); ++k) {
    if (std::filesystem::equivalent(found[k].second, just_written, ec)) continue;
    std::filesystem::remove(found[k].second, ec);
    // A parallel checkpoint's pieces (NAME.p0, NAME.p1, ...) go with their index.
    for (std::uint64_t piece = 0; std::filesystem::remove(found[k].second.string() + ".p" + std::to_string(piece), ec); ++piece) {
    }
  }
}

void trim_outputs_after(const std::string& dir, std::uint64_t step) {
  for (const char* name : {"stats.csv", "trajectory.csv"}) trim_csv_after(dir + "/" + name, step);
}

StatsCsv::StatsCsv(const std::string& dir, bool append, const std::vector<std::string>& probes) {
  std::string header = "step,time,kinetic,rotational,potential,elastic,contacts,max_overlap";
  for (const std::string& p : probes) header += "," + p;
  open_csv(out_, dir + "/stats.csv", header.c_str(), append);
}

void StatsCsv::write(const MeshSystem& sys, std::span<const double> probes) {
  const MeshStats s = sys.stats();
  row(sys.step_count(), sys.time(), {s.kinetic, s.rotational, s.potential, s.elastic}, s.contacts, s.max_overlap, probes);
}

void StatsCsv::write(const DemStats& s, std::uint64_t step, double time, std::span<const double> probes) {
  row(step, time, {s.kinetic, s.rotational, s.potential, s.elastic}, s.contacts, s.max_overlap, probes);
}

void StatsCsv::row(std::uint64_t step, double time, const std::array<double, 4>& energies, std::size_t contacts,
                   double max_overlap, std::span<const double> probes) {
  char buf[320];
  std::snprintf(buf, sizeof buf, "%" PRIu64 ",%.9g,%.9g,%.9g,%.9g,%.9g,%zu,%.9g", step, time, energies[0],
                energies[1], energies[2], energies[3], contacts, max_overlap);
  out_ << buf;
  for (double v : probes) {
    std::snprintf(buf, sizeof buf, ",%.9g", v);
    out_ << buf;
  }
  out_ << '\n';
  out_.flush();
}

TrajectoryCsv::TrajectoryCsv(const std::string& dir, std::vector<std::uint32_t> ids, bool append)
    : ids_(std::move(ids)) {
  if (ids_.empty()) return;
  open_csv(out_, dir + "/trajectory.csv", "step,time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz", append);
}

void TrajectoryCsv::write(const DemSystem::State& st) {
  if (ids_.empty()) return;
  const Particles& p = st.particles;
  // Find each id (the list is short).
  for (std::uint32_t id : ids_) {
    const auto it = std::find(p.id.begin(), p.id.end(), id);
    if (it == p.id.end()) throw Error("trajectory: particle " + std::to_string(id) + " does not exist");
    const std::size_t i = static_cast<std::size_t>(it - p.id.begin());
    const Vec3 f = st.force(i);
    row(st.step, st.time, id, {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i], f[0], f[1], f[2]});
  }
  out_.flush();
}

void TrajectoryCsv::write(const MeshSystem& sys) {
  if (ids_.empty()) return;
  const RigidBodies& b = sys.bodies();
  for (std::uint32_t id : ids_) {  // bodies keep their order: id i is body i
    const std::size_t i = id;
    const Vec3 w = sys.angular_velocity(i);
    row(sys.step_count(), sys.time(), id,
        {b.x[i], b.y[i], b.z[i], b.vx[i], b.vy[i], b.vz[i], w[0], w[1], w[2], b.fx[i], b.fy[i], b.fz[i]});
  }
  out_.flush();
}

void TrajectoryCsv::row(std::uint64_t step, double time, std::uint32_t id, const std::array<double, 12>& v) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%" PRIu64 ",%.9g,%u,%.12g,%.12g,%.12g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", step, time, id,
                v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11]);
  out_ << buf;
}

// ---------------------------------------------------------------------------------------------
// Checkpoints: "CASCADE-CKPT" (spheres) or "CASCADE-MESH" (bodies) in the container of
// output_files.hpp.

namespace {

constexpr char kMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'C', 'K', 'P', 'T'};
// Sphere checkpoints: version 2 keeps the forces without gravity (Particles); version 1 (with
// it) is read and converted; version 3 adds the counters of insertion and outlets.
constexpr std::uint32_t kSphereVersion = 3;
constexpr char kMeshMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'M', 'E', 'S', 'H'};
// A World (spheres and mesh bodies): named sections "spheres", "bodies", "sphere-body", and
// from version 2 "flow".
constexpr std::uint32_t kWorldVersion = 2;
constexpr char kWorldMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'W', 'R', 'L', 'D'};

/// Every array of the bodies, in checkpoint order (B: RigidBodies or const RigidBodies).
template <class B, class F>
void for_each_body_array(B& b, F&& f) {
  for (auto* a : {&b.x, &b.y, &b.z, &b.vx, &b.vy, &b.vz, &b.qw, &b.qx, &b.qy, &b.qz, &b.lx, &b.ly, &b.lz, &b.fx,
                  &b.fy, &b.fz, &b.tx, &b.ty, &b.tz, &b.mass, &b.inv_mass, &b.i1, &b.i2, &b.i3})
    f(*a);
  f(b.id);
  f(b.shape);
  f(b.material);
}

}  // namespace

namespace {

// The sections of a checkpoint, shared by the sphere, mesh and world checkpoints.
void put_spheres(Writer& w, const DemSystem::State& st, const DemSettings& s) {
  w.value<std::uint64_t>(st.particles.size());
  w.value<std::uint64_t>(s.materials.size());
  w.value<std::uint64_t>(s.walls.size());
  w.value(st.step);
  w.value(st.rebuilds);
  w.value(st.time);
  const Particles& p = st.particles;
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx,
                        &p.ty, &p.tz, &p.radius, &p.inv_mass, &p.inv_inertia})
    w.array(*a);
  w.array(p.id);
  w.array(p.material);
  w.array(st.nbr_begin);
  w.array(st.nbr);
  w.array(st.xi);
  w.array(st.wall_begin);
  w.array(st.wall);
  w.array(st.wall_xi);
  w.array(st.x0);
  w.array(st.y0);
  w.array(st.z0);
}

DemSystem::State get_spheres(Reader& r, std::uint32_t version, const DemSettings& s, const std::string& path) {
  const auto n = r.value<std::uint64_t>(), nm = r.value<std::uint64_t>(), nw = r.value<std::uint64_t>();
  if (nm != s.materials.size() || nw != s.walls.size())
    throw Error(path + ": the checkpoint was written for a scene with " + std::to_string(nm) + " materials and " +
                std::to_string(nw) + " walls, this scene has " + std::to_string(s.materials.size()) + " and " +
                std::to_string(s.walls.size()));
  DemSystem::State st;
  st.step = r.value<std::uint64_t>();
  st.rebuilds = r.value<std::uint64_t>();
  st.time = r.value<double>();
  Particles& p = st.particles;
  for (auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty,
                  &p.tz, &p.radius, &p.inv_mass, &p.inv_inertia})
    r.array(*a, n);
  r.array(p.id, n);
  r.array(p.material, n);
  r.array(st.nbr_begin, n + 1);
  r.array(st.nbr);
  r.array(st.xi);
  r.array(st.wall_begin, n + 1);
  r.array(st.wall);
  r.array(st.wall_xi);
  r.array(st.x0, n);
  r.array(st.y0, n);
  r.array(st.z0, n);
  st.gravity = s.gravity;
  if (version == 1)  // forces with gravity: without it, as this Cascade keeps them
    for (std::size_t i = 0; i < n; ++i) {
      const double m = 1.0 / p.inv_mass[i];
      p.fx[i] -= m * s.gravity[0], p.fy[i] -= m * s.gravity[1], p.fz[i] -= m * s.gravity[2];
    }
  return st;
}

// Insertion and outlet counters (the same layout in sphere and world checkpoints).
void put_flow(Writer& w, const FlowState* flow) {
  const FlowState none;
  const FlowState& f = flow ? *flow : none;
  w.value(f.next_id);
  w.array(f.inserted);
  w.array(f.inserted_mass);
  w.array(f.removed);
  w.array(f.removed_mass);
}

FlowState get_flow(Reader& r) {
  FlowState f;
  f.next_id = r.value<std::uint64_t>();
  r.array(f.inserted);
  r.array(f.inserted_mass);
  r.array(f.removed);
  r.array(f.removed_mass);
  return f;
}

void put_bodies(Writer& w, const MeshSystem::State& st, const MeshSystem& sys) {
  w.value<std::uint64_t>(st.bodies.size());
  w.value<std::uint64_t>(sys.shapes().size());
  w.value<std::uint64_t>(sys.settings().materials.size());
  w.value<std::uint64_t>(sys.settings().walls.size());
  w.value(st.step);
  w.value(st.time);
  for_each_body_array(st.bodies, [&](const auto& a) { w.array(a); });
}

MeshSystem::State get_bodies(Reader& r, const MeshSystem& sys, const std::string& path) {
  const auto n = r.value<std::uint64_t>(), ns = r.value<std::uint64_t>(), nm = r.value<std::uint64_t>(),
             nw = r.value<std::uint64_t>();
  if (n != sys.bodies().size() || ns != sys.shapes().size() || nm != sys.settings().materials.size() ||
      nw != sys.settings().walls.size())
    throw Error(path + ": the checkpoint was written for a scene with " + std::to_string(n) + " bodies, " +
                std::to_string(ns) + " shapes, " + std::to_string(nm) + " materials and " + std::to_string(nw) +
                " plane walls; this scene differs");
  MeshSystem::State st;
  st.step = r.value<std::uint64_t>();
  st.time = r.value<double>();
  for_each_body_array(st.bodies, [&](auto& a) { r.array(a, n); });
  return st;
}

// A named section of a world checkpoint: its name, then its contents.
using SectionName = char[12];
void put_section(Writer& w, const SectionName& name) { w.raw(name, sizeof name); }
void expect_section(Reader& r, const SectionName& name, const std::string& path) {
  char got[12];
  r.raw(got, sizeof got);
  if (std::memcmp(got, name, sizeof got) != 0)
    throw Error(path + ": damaged checkpoint (section '" + std::string(name, sizeof name) + "' expected)");
}
constexpr SectionName kSpheresSection = {'s', 'p', 'h', 'e', 'r', 'e', 's', 0, 0, 0, 0, 0};
constexpr SectionName kBodiesSection = {'b', 'o', 'd', 'i', 'e', 's', 0, 0, 0, 0, 0, 0};
constexpr SectionName kContactsSection = {'s', 'p', 'h', 'e', 'r', 'e', '-', 'b', 'o', 'd', 'y', 0};
constexpr SectionName kFlowSection = {'f', 'l', 'o', 'w', 0, 0, 0, 0, 0, 0, 0, 0};

}  // namespace

std::string write_checkpoint(const std::string& dir, const DemSystem::State& st, const DemSettings& s,
                             const FlowState* flow) {
  return write_checkpoint_file(dir, st.step, kMagic, [&](Writer& w) {
    put_spheres(w, st, s);
    put_flow(w, flow);
  }, kSphereVersion);
}

// ---------------------------------------------------------------------------------------------
// Parallel checkpoints: an index ("CASCADE-CIDX": the step, the counters, each piece's count
// and bounds) and a piece per process ("CASCADE-CPCE": its particles as records).

namespace {

constexpr char kIndexMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'C', 'I', 'D', 'X'};
constexpr char kPieceMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'C', 'P', 'C', 'E'};
constexpr std::uint32_t kPiecesVersion = 1;
constexpr std::uint64_t kMaxPieces = 1u << 20;

std::string piece_path(const std::string& index_path, std::uint64_t piece) {
  return index_path + ".p" + std::to_string(piece);
}

}  // namespace

std::string checkpoint_path(const std::string& dir, std::uint64_t step) { return checkpoint_file_name(dir, step); }

CheckpointPiece write_checkpoint_piece(const std::string& index_path, int piece, const DemSystem::LocalState& st) {
  using L = DemSystem::LocalState;
  CheckpointPiece out;
  out.count = st.count;
  out.bounds = {{1, 1, 1}, {0, 0, 0}};
  for (std::size_t q = 0, k = 0; k < st.count; ++k, q += L::record_length(st.records, q))
    for (int a = 0; a < 3; ++a) {
      const double v = st.records[q + static_cast<std::size_t>(a)];
      out.bounds.min[a] = k == 0 ? v : std::min(out.bounds.min[a], v);
      out.bounds.max[a] = k == 0 ? v : std::max(out.bounds.max[a], v);
    }
  write_container(piece_path(index_path, static_cast<std::uint64_t>(piece)), kPieceMagic, [&](Writer& w) {
    w.value(st.step);
    w.value<std::uint64_t>(static_cast<std::uint64_t>(piece));
    w.value<std::uint64_t>(st.count);
    w.array(st.records);
  }, kPiecesVersion);
  return out;
}

std::string write_checkpoint_index(const std::string& dir, const DemSystem::LocalState& st, const DemSettings& s,
                                   const FlowState* flow, std::span<const CheckpointPiece> pieces) {
  return write_checkpoint_file(dir, st.step, kIndexMagic, [&](Writer& w) {
    w.value<std::uint64_t>(s.materials.size());
    w.value<std::uint64_t>(s.walls.size());
    w.value(st.step);
    w.value(st.rebuilds);
    w.value(st.time);
    w.value(st.total);
    w.value<std::uint64_t>(pieces.size());
    for (const CheckpointPiece& p : pieces) {
      w.value(p.count);
      w.raw(p.bounds.min.data(), 3 * sizeof(double));
      w.raw(p.bounds.max.data(), 3 * sizeof(double));
    }
    put_flow(w, flow);
  }, kPiecesVersion);
}

bool is_checkpoint_index(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char got[12] = {};
  return in.read(got, sizeof got) && std::memcmp(got, kIndexMagic, sizeof got) == 0;
}

DemSystem::LocalState read_checkpoint_pieces(const std::string& path, const DemSettings& s, FlowState* flow,
                                             const std::function<bool(Vec3)>& keep, const Box& box) {
  using L = DemSystem::LocalState;
  DemSystem::LocalState st;
  std::vector<CheckpointPiece> pieces;
  read_checkpoint_file(path, kIndexMagic, [&](Reader& r) {
    const auto nm = r.value<std::uint64_t>(), nw = r.value<std::uint64_t>();
    if (nm != s.materials.size() || nw != s.walls.size())
      throw Error(path + ": the checkpoint was written for a scene with " + std::to_string(nm) + " materials and " +
                  std::to_string(nw) + " walls, this scene has " + std::to_string(s.materials.size()) + " and " +
                  std::to_string(s.walls.size()));
    st.step = r.value<std::uint64_t>();
    st.rebuilds = r.value<std::uint64_t>();
    st.time = r.value<double>();
    st.total = r.value<std::uint64_t>();
    const auto n = r.value<std::uint64_t>();
    constexpr std::uint64_t kPieceBytes = 8 + 6 * sizeof(double);
    if (n == 0 || n > kMaxPieces || n > r.left() / kPieceBytes) throw Error(path + ": damaged checkpoint index (piece count)");
    pieces.resize(n);
    std::uint64_t sum = 0;
    for (CheckpointPiece& p : pieces) {
      p.count = r.value<std::uint64_t>();
      r.raw(p.bounds.min.data(), 3 * sizeof(double));
      r.raw(p.bounds.max.data(), 3 * sizeof(double));
      if (p.count >= 0x80000000ull) throw Error(path + ": damaged checkpoint index (a piece's count)");
      sum += p.count;
    }
    if (sum != st.total) throw Error(path + ": damaged checkpoint index (the pieces' counts do not add up)");
    FlowState f = get_flow(r);
    if (flow) *flow = std::move(f);
    return 0;
  }, kPiecesVersion, kPiecesVersion);
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const CheckpointPiece& p = pieces[k];
    bool meets = p.count > 0;
    for (int a = 0; a < 3; ++a)
      meets = meets && !(p.bounds.max[a] < box.min[a]) && !(p.bounds.min[a] > box.max[a]);
    if (!meets) continue;
    const std::string file = piece_path(path, k);
    read_checkpoint_file(file, kPieceMagic, [&](Reader& r) {
      const auto step = r.value<std::uint64_t>(), index = r.value<std::uint64_t>(), count = r.value<std::uint64_t>();
      if (step != st.step || index != k || count != p.count)
        throw Error(file + ": this piece belongs to another checkpoint (step " + std::to_string(step) + ", piece " +
                    std::to_string(index) + ", " + std::to_string(count) + " particles; the index says step " +
                    std::to_string(st.step) + ", piece " + std::to_string(k) + ", " + std::to_string(p.count) + ")");
      std::vector<double> records;
      r.array(records);
      // This process's particles of the piece, record by record.
      std::uint64_t seen = 0;
      for (std::size_t q = 0; q < records.size(); ++seen) {
        const std::size_t len = L::record_length(records, q);
        if (len == 0) throw Error(file + ": damaged checkpoint piece (a particle's record)");
        if (keep({records[q], records[q + 1], records[q + 2]})) {
          st.records.insert(st.records.end(), records.begin() + static_cast<std::ptrdiff_t>(q),
                            records.begin() + static_cast<std::ptrdiff_t>(q + len));
          ++st.count;
        }
        q += len;
      }
      if (seen != count) throw Error(file + ": damaged checkpoint piece (its count and its records differ)");
      return 0;
    }, kPiecesVersion, kPiecesVersion);
  }
  return st;
}

DemSystem::State read_checkpoint(const std::string& path, const DemSettings& s, FlowState* flow) {
  return read_checkpoint_file(
      path, kMagic,
      [&](Reader& r, std::uint32_t version) {
        DemSystem::State st = get_spheres(r, version, s, path);
        FlowState f = version >= 3 ? get_flow(r) : FlowState{};
        if (flow) *flow = std::move(f);
        return st;
      },
      kSphereVersion, 1);
}

std::string write_mesh_checkpoint(const std::string& dir, const MeshSystem::State& st, const MeshSystem& sys) {
  return write_checkpoint_file(dir, st.step, kMeshMagic, [&](Writer& w) { put_bodies(w, st, sys); });
}

MeshSystem::State read_mesh_checkpoint(const std::string& path, const MeshSystem& sys) {
  return read_checkpoint_file(path, kMeshMagic, [&](Reader& r) { return get_bodies(r, sys, path); });
}

std::string write_world_checkpoint(const std::string& dir, const World::State& st, const World& world,
                                   const FlowState* flow) {
  return write_checkpoint_file(dir, st.spheres.step, kWorldMagic, [&](Writer& w) {
    put_section(w, kSpheresSection);
    put_spheres(w, st.spheres, world.spheres().settings());
    put_section(w, kBodiesSection);
    put_bodies(w, st.bodies, world.bodies());
    put_section(w, kContactsSection);
    w.value<std::uint64_t>(st.contacts.size());
    for (const auto& c : st.contacts) {
      w.value(c.sphere), w.value(c.body), w.value(c.triangle);
      for (double v : {c.point[0], c.point[1], c.point[2], c.normal[0], c.normal[1], c.normal[2], c.overlap,
                       c.spring[0], c.spring[1], c.spring[2]})
        w.value(v);
    }
    put_section(w, kFlowSection);
    put_flow(w, flow);
  }, kWorldVersion);
}

World::State read_world_checkpoint(const std::string& path, const World& world, FlowState* flow) {
  return read_checkpoint_file(path, kWorldMagic, [&](Reader& r, std::uint32_t version) {
    World::State st;
    expect_section(r, kSpheresSection, path);
    st.spheres = get_spheres(r, kSphereVersion, world.spheres().settings(), path);
    expect_section(r, kBodiesSection, path);
    st.bodies = get_bodies(r, world.bodies(), path);
    if (st.spheres.step != st.bodies.step)
      throw Error(path + ": damaged checkpoint (the spheres and the bodies are at different steps)");
    expect_section(r, kContactsSection, path);
    const auto n = r.value<std::uint64_t>();
    constexpr std::uint64_t kContactBytes = 3 * 4 + 10 * 8;
    if (n > r.left() / kContactBytes) throw Error(path + ": truncated checkpoint");
    st.contacts.resize(n);
    for (auto& c : st.contacts) {
      c.sphere = r.value<std::uint32_t>(), c.body = r.value<std::uint32_t>(), c.triangle = r.value<std::uint32_t>();
      for (double* v : {&c.point[0], &c.point[1], &c.point[2], &c.normal[0], &c.normal[1], &c.normal[2], &c.overlap,
                        &c.spring[0], &c.spring[1], &c.spring[2]})
        *v = r.value<double>();
      if (c.body >= world.bodies().bodies().size())
        throw Error(path + ": damaged checkpoint (a sphere–body contact names body " + std::to_string(c.body) + ")");
    }
    FlowState f;
    if (version >= 2) {
      expect_section(r, kFlowSection, path);
      f = get_flow(r);
    }
    if (flow) *flow = std::move(f);
    return st;
  }, kWorldVersion, 1);
}

}  // namespace cascade
