// Frames (particles, walls, the .pvd series and .pvtp pieces), stats.csv and trajectory.csv;
// the checkpoints are in checkpoints.cpp.
#include "cascade/io/dem_output.hpp"

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <span>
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

// The arrays of a particle frame, in file order (a .pvtp index declares them again); the last
// two only with the stress.
constexpr std::array<FrameArray, 8> kParticleFrameArrays = {{{VtkValues::u32, "id", 1},
                                                             {VtkValues::field, "radius", 1},
                                                             {VtkValues::field, "velocity", 3},
                                                             {VtkValues::field, "angular_velocity", 3},
                                                             {VtkValues::field, "force", 3},
                                                             {VtkValues::i32, "material", 1},
                                                             {VtkValues::field, "stress", 9},
                                                             {VtkValues::u32, "coordination", 1}}};

void write_particles_to(const std::string& path, const DemSystem::State& state, const ContactFields* fields,
                        VtkFormat format) {
  const Particles& p = state.particles;
  const std::size_t n = p.size();
  AtomicFile file(path);
  VtkXmlFile x(file.get(), format, "PolyData");
  std::fprintf(x.file(), "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"0\" "
                         "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", n, n);
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  x.text("      <Points>\n");
  x.array(VtkValues::position, "position", 3, n, [&](std::size_t i, int c) { return pos[c][i]; });
  x.text("      </Points>\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
  const double* v[3] = {p.vx.data(), p.vy.data(), p.vz.data()};
  const double* w[3] = {p.wx.data(), p.wy.data(), p.wz.data()};
  x.array(VtkValues::u32, "id", 1, n, [&](std::size_t i, int) { return p.id[i]; });
  x.array(VtkValues::field, "radius", 1, n, [&](std::size_t i, int) { return p.radius[i]; });
  x.array(VtkValues::field, "velocity", 3, n, [&](std::size_t i, int c) { return v[c][i]; });
  x.array(VtkValues::field, "angular_velocity", 3, n, [&](std::size_t i, int c) { return w[c][i]; });
  x.array(VtkValues::field, "force", 3, n, [&](std::size_t i, int c) { return state.force(i)[c]; });
  x.array(VtkValues::i32, "material", 1, n, [&](std::size_t i, int) { return p.material[i]; });
  if (fields) {
    x.array(VtkValues::field, "stress", 9, n,
            [&](std::size_t i, int c) { return fields->stress[i][static_cast<std::size_t>(c)]; });
    x.array(VtkValues::u32, "coordination", 1, n, [&](std::size_t i, int) { return fields->coordination[i]; });
  }
  x.text("      </PointData>\n      <Verts>\n");
  x.array(VtkValues::i64, "connectivity", 1, n, [&](std::size_t i, int) { return std::int64_t(i); });
  x.array(VtkValues::i64, "offsets", 1, n, [&](std::size_t i, int) { return std::int64_t(i + 1); });
  x.text("      </Verts>\n    </Piece>\n  </PolyData>\n");
  x.finish();
  file.commit();
}

std::string piece_name(std::uint64_t step, int piece) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "pieces/particles_%06" PRIu64 "_p%d.vtp", step, piece);
  return buf;
}

}  // namespace

std::string write_particles_vtp(const std::string& dir, const DemSystem::State& state, const ContactFields* fields,
                                VtkFormat format) {
  const std::string name = frame_name(state.step);
  write_particles_to(dir + "/" + name, state, fields, format);
  return name;
}

void write_particles_piece(const std::string& dir, const DemSystem::State& state, int piece, VtkFormat format,
                           const ContactFields* fields) {
  make_pieces_folder(dir);
  write_particles_to(dir + "/" + piece_name(state.step, piece), state, fields, format);
}

std::string write_particles_pvtp(const std::string& dir, std::uint64_t step, int pieces, VtkFormat format, bool stress) {
  char name[96];
  std::snprintf(name, sizeof name, "particles_%06" PRIu64 ".pvtp", step);
  std::vector<std::string> sources;
  for (int k = 0; k < pieces; ++k) sources.push_back(piece_name(step, k));
  const std::span<const FrameArray> arrays(kParticleFrameArrays.data(), stress ? kParticleFrameArrays.size() : 6);
  write_pvtp_index(dir + "/" + name, "PPointData", "Scalars=\"radius\" Vectors=\"velocity\"", arrays, sources, format);
  return name;
}

std::string write_mesh_particles_vtp(const std::string& dir, const MeshSystem& sys, const char* prefix, VtkFormat format) {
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
  VtkXmlFile x(file.get(), format, "PolyData");
  std::fprintf(x.file(), "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
                         "NumberOfStrips=\"0\" NumberOfPolys=\"%zu\">\n      <Points>\n", nv, nt);
  x.array(VtkValues::position, "position", 3, nv, [&](std::size_t i, int c) { return pos[i][c]; });
  x.text("      </Points>\n      <PointData Vectors=\"velocity\">\n");
  x.array(VtkValues::field, "velocity", 3, nv, [&](std::size_t i, int c) { return vel[i][c]; });
  x.text("      </PointData>\n      <CellData Scalars=\"id\">\n");
  x.array(VtkValues::u32, "id", 1, nt, [&](std::size_t i, int) { return cell_id[i]; });
  x.array(VtkValues::i32, "material", 1, nt, [&](std::size_t i, int) { return cell_material[i]; });
  x.array(VtkValues::i32, "fixed", 1, nt, [&](std::size_t i, int) { return cell_fixed[i]; });
  x.text("      </CellData>\n      <Polys>\n");
  // One component: VTK reads connectivity as a flat list cut by the offsets (a connectivity
  // of 3 components is refused by vtkXMLPolyDataReader, and ParaView shows nothing).
  x.array(VtkValues::i64, "connectivity", 1, 3 * nt, [&](std::size_t i, int) { return std::int64_t(tris[i / 3][i % 3]); });
  x.array(VtkValues::i64, "offsets", 1, nt, [&](std::size_t i, int) { return std::int64_t(3 * (i + 1)); });
  x.text("      </Polys>\n    </Piece>\n  </PolyData>\n");
  x.finish();
  file.commit();
  return name;
}

void write_walls_vtp(const std::string& dir, const DemSettings& s, VtkFormat format) {
  write_walls_vtp(dir, s.walls, s.domain, format);
}

void write_walls_vtp(const std::string& dir, const std::vector<Wall>& walls, const Box& domain, VtkFormat format) {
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
  VtkXmlFile x(file.get(), format, "PolyData");
  std::fprintf(x.file(), "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
                         "NumberOfStrips=\"0\" NumberOfPolys=\"%zu\">\n      <Points>\n", np, nq);
  x.array(VtkValues::position, "position", 3, np, [&](std::size_t i, int c) { return corners[i][c]; });
  x.text("      </Points>\n      <CellData>\n");
  x.array(VtkValues::i32, "material", 1, nq, [&](std::size_t i, int) { return s.walls[i].material; });
  x.text("      </CellData>\n      <Polys>\n");
  x.array(VtkValues::i64, "connectivity", 1, 4 * nq, [&](std::size_t i, int) { return std::int64_t(i); });
  x.array(VtkValues::i64, "offsets", 1, nq, [&](std::size_t i, int) { return std::int64_t(4 * (i + 1)); });
  x.text("      </Polys>\n    </Piece>\n  </PolyData>\n");
  x.finish();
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

StatsCsv::StatsCsv(const std::string& dir, bool append, const std::vector<std::string>& probes, bool dissipated)
    : dissipated_(dissipated) {
  std::string header = "step,time,kinetic,rotational,potential,elastic,contacts,max_overlap";
  if (dissipated) header += ",dissipated";
  for (const std::string& p : probes) header += "," + p;
  open_csv(out_, dir + "/stats.csv", header.c_str(), append);
}

void StatsCsv::write(const MeshSystem& sys, std::span<const double> probes) {
  const MeshStats s = sys.stats();
  row(sys.step_count(), sys.time(), {s.kinetic, s.rotational, s.potential, s.elastic}, s.contacts, s.max_overlap,
      &s.dissipated, probes);
}

void StatsCsv::write(const DemStats& s, std::uint64_t step, double time, std::span<const double> probes) {
  row(step, time, {s.kinetic, s.rotational, s.potential, s.elastic}, s.contacts, s.max_overlap, &s.dissipated, probes);
}

void StatsCsv::row(std::uint64_t step, double time, const std::array<double, 4>& energies, std::size_t contacts,
                   double max_overlap, const double* dissipated, std::span<const double> probes) {
  char buf[320];
  std::snprintf(buf, sizeof buf, "%" PRIu64 ",%.9g,%.9g,%.9g,%.9g,%.9g,%zu,%.9g", step, time, energies[0],
                energies[1], energies[2], energies[3], contacts, max_overlap);
  out_ << buf;
  if (dissipated_) {
    std::snprintf(buf, sizeof buf, ",%.9g", dissipated ? *dissipated : 0.0);
    out_ << buf;
  }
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

}  // namespace cascade
