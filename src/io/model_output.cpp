#include "cascade/io/model_output.hpp"

#include <cinttypes>
#include <cmath>

#include "cascade/core/atomic_file.hpp"
#include "output_files.hpp"

namespace cascade {

using namespace io_detail;

namespace {

struct Field {
  const char* name;
  std::span<const double> values;
};

// Points with id, velocity, radius (the size a renderer draws them at) and scalar fields, as
// VTK XML PolyData vertices.
std::string write_points_vtp(const std::string& dir, const std::string& name, const models::ParticleSet& p,
                             double radius, std::initializer_list<Field> fields, VtkFormat format) {
  const std::size_t n = p.size();
  AtomicFile file(dir + "/" + name);
  VtkXmlFile x(file.get(), format, "PolyData");
  std::fprintf(x.file(), "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"0\" "
                  "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", n, n);
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  const double* v[3] = {p.vx.data(), p.vy.data(), p.vz.data()};
  x.text("      <Points>\n");
  x.array(VtkValues::position, "position", 3, n, [&](std::size_t i, int c) { return pos[c][i]; });
  x.text("      </Points>\n      <PointData Vectors=\"velocity\">\n");
  x.array(VtkValues::u32, "id", 1, n, [&](std::size_t i, int) { return p.id[i]; });
  x.array(VtkValues::field, "velocity", 3, n, [&](std::size_t i, int c) { return v[c][i]; });
  x.array(VtkValues::field, "radius", 1, n, [&](std::size_t, int) { return radius; });
  for (const Field& fl : fields) x.array(VtkValues::field, fl.name, 1, n, [&](std::size_t i, int) { return fl.values[i]; });
  x.text("      </PointData>\n      <Verts>\n");
  x.array(VtkValues::i64, "connectivity", 1, n, [&](std::size_t i, int) { return std::int64_t(i); });
  x.array(VtkValues::i64, "offsets", 1, n, [&](std::size_t i, int) { return std::int64_t(i + 1); });
  x.text("      </Verts>\n    </Piece>\n  </PolyData>\n");
  x.finish();
  file.commit();
  return name;
}

std::string header(const char* model_columns, const std::vector<std::string>& probes) {
  std::string h = std::string("step,time,kinetic,potential,") + model_columns;
  for (const std::string& p : probes) h += "," + p;
  return h;
}

constexpr char kSphMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'S', 'P', 'H', ' '};
constexpr char kFireMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'F', 'I', 'R', 'E'};
constexpr char kVortexMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'V', 'O', 'R', 'T'};
constexpr char kSpringMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'S', 'P', 'R', 'M'};

}  // namespace

std::string write_model_vtp(const std::string& dir, const models::SphSystem& sys, const char* prefix, VtkFormat format) {
  return write_points_vtp(dir, frame_name(sys.step_count(), prefix), sys.particles(), 0.5 * sys.settings().spacing,
                          {{"density", sys.density()}, {"pressure", sys.pressure()}}, format);
}

std::string write_model_vtp(const std::string& dir, const models::SpringMassSystem& sys, const char* prefix, VtkFormat format) {
  return write_points_vtp(dir, frame_name(sys.step_count(), prefix), sys.particles(), sys.settings().radius, {}, format);
}

std::string write_model_vtp(const std::string& dir, const models::FireSystem& sys, const char* prefix, VtkFormat format) {
  return write_points_vtp(dir, frame_name(sys.step_count(), prefix), sys.particles(), 0.5 * sys.settings().cell_size,
                          {{"temperature", sys.temperature()}, {"age", sys.age()}}, format);
}

std::string write_model_vtp(const std::string& dir, const models::VortexSystem& sys, const std::string& prefix, VtkFormat format) {
  const models::Vortons& v = sys.vortons();
  std::vector<double> strength(v.size()), vorticity(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    strength[i] = std::sqrt(v.ax[i] * v.ax[i] + v.ay[i] * v.ay[i] + v.az[i] * v.az[i]);
    vorticity[i] = strength[i] / sys.settings().volume;
  }
  std::string name = frame_name(sys.step_count());
  name.replace(0, name.find('_'), prefix);
  return write_points_vtp(dir, name, v.p, sys.settings().core,
                          {{"strength", strength}, {"vorticity", vorticity}, {"temperature", v.temperature}}, format);
}

void write_boundary_vtp(const std::string& dir, const models::SphSystem& sys, VtkFormat format) {
  write_points_vtp(dir, "boundary.vtp", sys.boundary(), 0.5 * sys.settings().spacing, {}, format);
}

ModelStatsCsv::ModelStatsCsv(const std::string& dir, bool append, const models::SphSystem&,
                             const std::vector<std::string>& probes) {
  open_csv(out_, dir + "/stats.csv", header("max_density_error,mean_density_error,max_speed", probes).c_str(), append);
}

ModelStatsCsv::ModelStatsCsv(const std::string& dir, bool append, const models::SpringMassSystem&,
                             const std::vector<std::string>& probes) {
  open_csv(out_, dir + "/stats.csv", header("elastic,contacts,max_overlap", probes).c_str(), append);
}

ModelStatsCsv::ModelStatsCsv(const std::string& dir, bool append, const models::FireSystem&,
                             const std::vector<std::string>& probes) {
  open_csv(out_, dir + "/stats.csv", header("particles,emitted,mean_temperature,max_temperature", probes).c_str(), append);
}

void ModelStatsCsv::write(const models::FireSystem& sys, std::span<const double> probes) {
  const models::FireStats s = sys.stats();
  const double v[] = {s.energy.kinetic, s.energy.potential, double(s.alive), double(s.emitted), s.mean_temperature,
                      s.max_temperature};
  row(sys.step_count(), sys.time(), v, probes);
}

ModelStatsCsv::ModelStatsCsv(const std::string& dir, bool append, const models::VortexSystem&,
                             const std::vector<std::string>& probes) {
  std::string h = "step,time,vortons,strength_x,strength_y,strength_z,max_speed";
  for (const std::string& p : probes) h += "," + p;
  open_csv(out_, dir + "/stats.csv", h.c_str(), append);
}

void ModelStatsCsv::write(const models::VortexSystem& sys, std::span<const double> probes) {
  const Vec3 a = sys.total_strength();
  double vmax = 0;
  const models::ParticleSet& p = sys.particles();
  for (std::size_t i = 0; i < p.size(); ++i) vmax = std::max(vmax, std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]));
  const double v[] = {double(p.size()), a[0], a[1], a[2], vmax};
  row(sys.step_count(), sys.time(), v, probes);
}

void ModelStatsCsv::write(const models::SphSystem& sys, std::span<const double> probes) {
  const models::SphStats s = sys.stats();
  const double v[] = {s.energy.kinetic, s.energy.potential, s.max_density_error, s.mean_density_error, s.max_speed};
  row(sys.step_count(), sys.time(), v, probes);
}

void ModelStatsCsv::write(const models::SpringMassSystem& sys, std::span<const double> probes) {
  const models::SpringMassStats s = sys.stats();
  const double v[] = {s.energy.kinetic, s.energy.potential, s.elastic, double(s.contacts), s.max_overlap};
  row(sys.step_count(), sys.time(), v, probes);
}

void ModelStatsCsv::row(std::uint64_t step, double time, std::span<const double> values,
                        std::span<const double> probes) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%" PRIu64 ",%.9g", step, time);
  out_ << buf;
  for (auto list : {values, probes})
    for (double v : list) {
      std::snprintf(buf, sizeof buf, ",%.9g", v);
      out_ << buf;
    }
  out_ << '\n';
  out_.flush();
}

namespace io_detail {

void put_model_state(Writer& w, const models::ModelState& st) {
  w.value(st.step);
  w.value(st.time);
  const models::ParticleSet& p = st.particles;
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az}) w.array(*a);
  w.array(p.id);
  for (const auto* a : {&st.x0, &st.y0, &st.z0}) w.array(*a);
}

models::ModelState get_model_state(Reader& r, std::size_t particles, const std::string& path) {
  models::ModelState st;
  st.step = r.value<std::uint64_t>();
  st.time = r.value<double>();
  models::ParticleSet& p = st.particles;
  for (auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az}) r.array(*a, particles);
  r.array(p.id, particles);
  for (auto* a : {&st.x0, &st.y0, &st.z0}) r.array(*a, particles);
  for (std::uint32_t id : p.id)
    if (id >= particles) throw Error(path + ": corrupt checkpoint (a particle id is out of range)");
  return st;
}

void write_vortex_state(Writer& w, const models::VortexSystem::State& st) {
  w.value(st.step);
  w.value(st.time);
  const models::Vortons& v = st.vortons;
  for (const auto* a : {&v.p.x, &v.p.y, &v.p.z, &v.p.vx, &v.p.vy, &v.p.vz, &v.ax, &v.ay, &v.az, &v.temperature}) w.array(*a);
  w.array(v.p.id);
  w.value<std::uint8_t>(st.passive.random.empty() ? 0 : 1);
  if (!st.passive.random.empty()) write_fire_state(w, st.passive);
}

models::VortexSystem::State read_vortex_state(Reader& r, std::size_t vortons, std::size_t emitters, const std::string& path) {
  models::VortexSystem::State st;
  st.step = r.value<std::uint64_t>();
  st.time = r.value<double>();
  models::Vortons& v = st.vortons;
  for (auto* a : {&v.p.x, &v.p.y, &v.p.z, &v.p.vx, &v.p.vy, &v.p.vz, &v.ax, &v.ay, &v.az, &v.temperature}) r.array(*a, vortons);
  r.array(v.p.id, vortons);
  v.p.ax.assign(vortons, 0.0), v.p.ay.assign(vortons, 0.0), v.p.az.assign(vortons, 0.0);
  const bool passive = r.value<std::uint8_t>() != 0;
  if (passive != (emitters > 0))
    throw Error(path + ": the checkpoint was written for a vortex scene " + (passive ? "with" : "without") +
                " passive fire particles");
  if (passive) st.passive = read_fire_state(r, emitters);
  return st;
}

}  // namespace io_detail

std::string write_model_checkpoint(const std::string& dir, const models::ModelState& st, bool sph) {
  return write_checkpoint_file(dir, st.step, sph ? kSphMagic : kSpringMagic, [&](Writer& w) {
    put_model_state(w, st);
  });
}

models::ModelState read_model_checkpoint(const std::string& path, std::size_t particles, bool sph) {
  return read_checkpoint_file(path, sph ? kSphMagic : kSpringMagic, [&](Reader& r) {
    return get_model_state(r, particles, path);
  });
}

namespace io_detail {

void write_fire_state(Writer& w, const models::FireSystem::State& st) {
  w.value(st.step);
  w.value(st.emitted);
  w.value(st.time);
  const models::ParticleSet& p = st.particles;
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &st.temperature, &st.age, &st.lifetime})
    w.array(*a);
  w.array(p.id);
  w.array(st.owed);
  w.array(st.random);
}

models::FireSystem::State read_fire_state(Reader& r, std::size_t emitters) {
  models::FireSystem::State st;
  st.step = r.value<std::uint64_t>();
  st.emitted = r.value<std::uint64_t>();
  st.time = r.value<double>();
  models::ParticleSet& p = st.particles;
  r.array(p.x);
  const std::size_t n = p.x.size();
  for (auto* a : {&p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &st.temperature, &st.age, &st.lifetime})
    r.array(*a, n);
  r.array(p.id, n);
  r.array(st.owed, emitters);
  r.array(st.random, emitters);
  return st;
}

}  // namespace io_detail

std::string write_fire_checkpoint(const std::string& dir, const models::FireSystem::State& st) {
  return write_checkpoint_file(dir, st.step, kFireMagic, [&](Writer& w) { write_fire_state(w, st); });
}

models::FireSystem::State read_fire_checkpoint(const std::string& path, std::size_t emitters) {
  return read_checkpoint_file(path, kFireMagic, [&](Reader& r) { return read_fire_state(r, emitters); });
}

std::string write_vortex_checkpoint(const std::string& dir, const models::VortexSystem::State& st) {
  return write_checkpoint_file(dir, st.step, kVortexMagic, [&](Writer& w) { write_vortex_state(w, st); });
}

models::VortexSystem::State read_vortex_checkpoint(const std::string& path, std::size_t vortons, std::size_t emitters) {
  return read_checkpoint_file(path, kVortexMagic, [&](Reader& r) { return read_vortex_state(r, vortons, emitters, path); });
}

}  // namespace cascade
