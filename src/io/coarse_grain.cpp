#include "cascade/io/coarse_grain.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <optional>

#include "cascade/core/atomic_file.hpp"
#include "cascade/core/error.hpp"
#include "output_files.hpp"

namespace cascade {

using namespace io_detail;

namespace {

// Calls f(index in the piece, weight) for the piece's grid points within 3 w of x. The weights
// are the Gaussian's, cut at 3 w and scaled so that over all the lattice's points in reach
// (those off the grid or off the piece too) they sum to 1 / cell³: each particle deposits
// exactly its mass, however the grid's points fall around it. A point's value so depends only
// on the particles within reach of it, whichever piece holds it.
template <class F>
void deposit(const CoarseGrainedFields& g, const Vec3& x, double w, F&& f) {
  const double reach = 3 * w, inv2w2 = 1 / (2 * w * w);
  long lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<long>(std::ceil((x[a] - reach - g.origin[a]) / g.spacing));
    hi[a] = static_cast<long>(std::floor((x[a] + reach - g.origin[a]) / g.spacing));
  }
  auto each = [&](auto&& visit) {
    for (long k = lo[2]; k <= hi[2]; ++k)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long i = lo[0]; i <= hi[0]; ++i) {
          const double dx = g.origin[0] + g.spacing * double(i) - x[0], dy = g.origin[1] + g.spacing * double(j) - x[1],
                       dz = g.origin[2] + g.spacing * double(k) - x[2];
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 <= reach * reach) visit(i, j, k, std::exp(-r2 * inv2w2));
        }
  };
  double sum = 0;
  each([&](long, long, long, double e) { sum += e; });
  if (!(sum > 0)) return;
  const double scale = 1.0 / (sum * g.spacing * g.spacing * g.spacing);
  const long first[3] = {long(g.first[0]), long(g.first[1]), long(g.first[2])};
  each([&](long i, long j, long k, double e) {
    i -= first[0], j -= first[1], k -= first[2];
    if (i < 0 || j < 0 || k < 0 || i >= long(g.dims[0]) || j >= long(g.dims[1]) || k >= long(g.dims[2])) return;
    f(std::size_t(i) + g.dims[0] * (std::size_t(j) + g.dims[1] * std::size_t(k)), e * scale);
  });
}

std::size_t slot_of(const Particles& p, std::uint32_t id) {
  const auto it = std::lower_bound(p.id.begin(), p.id.end(), id);
  return it != p.id.end() && *it == id ? static_cast<std::size_t>(it - p.id.begin()) : p.size();
}

// What the fields are made of: the particles in id order (position, velocity, 1/m) and the
// contacts in contact_records' order (point, lever, force on the particle).
constexpr std::size_t kParticleRow = 8;  // x, v, 1/m, id
constexpr std::size_t kContactRow = 12;  // point, id, kind, partner, lever, force
struct Deposits {
  std::vector<double> particles, contacts;
};

// A contact's row: the lever from the particle to its partner's centre (`partner`: where known),
// or to the contact point.
void add_contact(std::vector<double>& rows, const ContactRecord& c, const Vec3& centre, const Vec3* partner,
                 const PeriodicAxes& periodic) {
  const Vec3 lever = periodic.nearest(partner ? sub(*partner, centre) : sub(c.point, centre));
  const Vec3 f = add(c.normal_force, c.tangential_force);
  rows.insert(rows.end(), {c.point[0], c.point[1], c.point[2], double(c.id), double(static_cast<int>(c.kind)),
                           double(c.partner), lever[0], lever[1], lever[2], f[0], f[1], f[2]});
}

void add_particle(std::vector<double>& rows, const Particles& p, std::size_t q) {
  rows.insert(rows.end(), {p.x[q], p.y[q], p.z[q], p.vx[q], p.vy[q], p.vz[q], p.inv_mass[q], double(p.id[q])});
}

// The whole grid's lattice over `box` (no values).
CoarseGrainedFields lattice(const Box& box, const CoarseGrainSettings& s) {
  if (!(s.cell > 0) || !std::isfinite(s.cell)) throw Error("coarse graining: the cell must be a positive length");
  CoarseGrainedFields g;
  g.origin = box.min, g.spacing = s.cell;
  double points = 1;
  for (int a = 0; a < 3; ++a) {
    const double n = std::floor((box.max[a] - box.min[a]) / s.cell) + 1;
    points *= n;
    g.whole[a] = static_cast<std::size_t>(std::min(n, 1e7));
  }
  if (points > 1e7)
    throw Error("coarse graining: a cell of " + std::to_string(s.cell) + " m puts more than 10^7 points in the domain");
  return g;
}

// The fields on g's points from the deposits.
void fill(CoarseGrainedFields& g, const Deposits& d, double w) {
  const std::size_t n = g.dims[0] * g.dims[1] * g.dims[2];
  g.density.assign(n, 0.0), g.velocity.assign(3 * n, 0.0), g.kinetic_stress.assign(9 * n, 0.0),
      g.contact_stress.assign(9 * n, 0.0);
  // Density and momentum, then the velocity, then the fluctuations about it.
  for (std::size_t q = 0; q < d.particles.size(); q += kParticleRow) {
    const double* r = &d.particles[q];
    const double m = 1.0 / r[6];
    deposit(g, {r[0], r[1], r[2]}, w, [&](std::size_t k, double phi) {
      g.density[k] += m * phi;
      g.velocity[3 * k] += m * r[3] * phi, g.velocity[3 * k + 1] += m * r[4] * phi, g.velocity[3 * k + 2] += m * r[5] * phi;
    });
  }
  for (std::size_t k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) g.velocity[3 * k + a] = g.density[k] > 0 ? g.velocity[3 * k + a] / g.density[k] : 0.0;
  for (std::size_t q = 0; q < d.particles.size(); q += kParticleRow) {
    const double* r = &d.particles[q];
    const double m = 1.0 / r[6];
    deposit(g, {r[0], r[1], r[2]}, w, [&](std::size_t k, double phi) {
      const double v[3] = {r[3] - g.velocity[3 * k], r[4] - g.velocity[3 * k + 1], r[5] - g.velocity[3 * k + 2]};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) g.kinetic_stress[9 * k + static_cast<std::size_t>(3 * a + b)] -= m * v[a] * v[b] * phi;
    });
  }
  for (std::size_t q = 0; q < d.contacts.size(); q += kContactRow) {
    const double* c = &d.contacts[q];
    const double* branch = c + 6;
    const double* f = c + 9;
    deposit(g, {c[0], c[1], c[2]}, w, [&](std::size_t k, double phi) {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) g.contact_stress[9 * k + static_cast<std::size_t>(3 * a + b)] += branch[a] * f[b] * phi;
    });
  }
}

// Rows of `fields` doubles sorted by the keys at `key` … `key + keys − 1` (ascending, in turn).
void sort_rows(std::vector<double>& rows, std::size_t fields, std::size_t key, std::size_t keys) {
  const std::size_t n = rows.size() / fields;
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(i);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return std::lexicographical_compare(&rows[a * fields + key], &rows[a * fields + key + keys], &rows[b * fields + key],
                                        &rows[b * fields + key + keys]);
  });
  std::vector<double> sorted;
  sorted.reserve(rows.size());
  for (const std::uint32_t i : order) sorted.insert(sorted.end(), &rows[i * fields], &rows[i * fields] + fields);
  rows = std::move(sorted);
}

// The index of the first lattice point at or past v along axis a (0 … whole).
std::size_t first_point_from(const CoarseGrainedFields& g, int a, double v) {
  const double guess = std::ceil((v - g.origin[a]) / g.spacing);
  auto i = static_cast<std::size_t>(std::clamp(guess, 0.0, double(g.whole[a])));
  while (i > 0 && g.origin[a] + g.spacing * double(i - 1) >= v) --i;
  while (i < g.whole[a] && g.origin[a] + g.spacing * double(i) < v) ++i;
  return i;
}

}  // namespace

CoarseGrainedFields coarse_grain(const DemSystem::State& state, const std::vector<ContactRecord>& contacts,
                                 const Box& box, const CoarseGrainSettings& s, const PeriodicAxes& periodic) {
  CoarseGrainedFields g = lattice(box, s);
  g.dims = g.whole;
  const Particles& p = state.particles;
  Deposits d;
  d.particles.reserve(kParticleRow * p.size());
  for (std::size_t q = 0; q < p.size(); ++q) add_particle(d.particles, p, q);
  d.contacts.reserve(kContactRow * contacts.size());
  for (const ContactRecord& c : contacts) {
    const std::size_t i = slot_of(p, c.id);
    if (i == p.size()) continue;
    const Vec3 centre{p.x[i], p.y[i], p.z[i]};
    std::optional<Vec3> partner;
    if (c.kind == ContactRecord::Partner::kParticle)
      if (const std::size_t j = slot_of(p, c.partner); j < p.size()) partner = Vec3{p.x[j], p.y[j], p.z[j]};
    add_contact(d.contacts, c, centre, partner ? &*partner : nullptr, periodic);
  }
  fill(g, d, s.width > 0 ? s.width : s.cell);
  return g;
}

CoarseGrainedFields coarse_grain_piece(const DemSystem& sys, Halo& halo, const DemSystem::State& owned,
                                       const std::vector<ContactRecord>& own_rows, const Box& box, const CoarseGrainSettings& s) {
  CoarseGrainedFields g = lattice(box, s);
  const double w = s.width > 0 ? s.width : s.cell;
  // This process's points: those in its sub-domain [min, max) and the next one's first.
  const Box mine = halo.owned_box();
  bool empty = false;
  for (int a = 0; a < 3; ++a) {
    const std::size_t lo = mine.min[a] <= box.min[a] ? 0 : first_point_from(g, a, mine.min[a]);
    const std::size_t end = mine.max[a] >= box.max[a] ? g.whole[a] : first_point_from(g, a, mine.max[a]);
    empty |= lo >= end;
    g.first[a] = lo;
    g.dims[a] = lo < end ? std::min(end + 1, g.whole[a]) - lo : 0;
  }
  if (empty) g.dims = {0, 0, 0};
  // Everything within the kernel's reach of those points: the shared layer is a cell past the
  // sub-domain, the reach 3 w (a little more, for the rounding of the sub-domain's edge).
  const double width = (3 * w + s.cell) * (1 + 1e-9);
  const PeriodicAxes periodic = PeriodicAxes::of(sys.settings());
  Deposits d;
  for (std::size_t q = 0; q < owned.particles.size(); ++q) add_particle(d.particles, owned.particles, q);
  const CentresById centre(sys.particles());  // the levers' ends: owned particles and ghosts
  for (const ContactRecord& c : own_rows) {
    const std::optional<Vec3> x = centre(c.id);
    if (!x) continue;
    const std::optional<Vec3> partner = c.kind == ContactRecord::Partner::kParticle ? centre(c.partner) : std::nullopt;
    add_contact(d.contacts, c, *x, partner ? &*partner : nullptr, periodic);
  }
  // Each particle and contact once over all processes: the others' near ones join this one's.
  const std::vector<double> particles = halo.share_near(d.particles, kParticleRow, width);
  const std::vector<double> contacts = halo.share_near(d.contacts, kContactRow, width);
  d.particles.insert(d.particles.end(), particles.begin(), particles.end());
  d.contacts.insert(d.contacts.end(), contacts.begin(), contacts.end());
  sort_rows(d.particles, kParticleRow, 7, 1);  // by id: the whole state's order
  sort_rows(d.contacts, kContactRow, 3, 3);    // by (id, kind, partner): contact_records' order
  fill(g, d, w);
  return g;
}

namespace {

constexpr FrameArray kFieldArrays[] = {{VtkValues::field, "density", 1},
                                       {VtkValues::field, "velocity", 3},
                                       {VtkValues::field, "kinetic_stress", 9},
                                       {VtkValues::field, "contact_stress", 9}};

std::string fields_name(std::uint64_t step, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof name, "fields_%06" PRIu64 ".%s", step, ext);
  return name;
}

std::string fields_piece_name(std::uint64_t step, int piece) {
  char name[96];
  std::snprintf(name, sizeof name, "pieces/fields_%06" PRIu64 "_p%d.vti", step, piece);
  return name;
}

// "x0 x1 y0 y1 z0 z1", VTK's extent of the points a piece holds.
std::string extent_of(const std::array<std::size_t, 3>& first, const std::array<std::size_t, 3>& dims) {
  char text[160];
  std::snprintf(text, sizeof text, "%zu %zu %zu %zu %zu %zu", first[0], first[0] + dims[0] - 1, first[1],
                first[1] + dims[1] - 1, first[2], first[2] + dims[2] - 1);
  return text;
}

void write_fields_to(const std::string& path, const CoarseGrainedFields& g, VtkFormat format) {
  AtomicFile file(path);
  VtkXmlFile x(file.get(), format, "ImageData");
  std::FILE* f = x.file();
  const std::size_t n = g.density.size();
  // A piece is a grid of its own (its extent also the whole one), on the whole grid's lattice.
  const std::string extent = extent_of(g.first, g.dims);
  std::fprintf(f, "  <ImageData WholeExtent=\"%s\" Origin=\"%.17g %.17g %.17g\" Spacing=\"%.17g %.17g %.17g\">\n",
               extent.c_str(), g.origin[0], g.origin[1], g.origin[2], g.spacing, g.spacing, g.spacing);
  std::fprintf(f, "    <Piece Extent=\"%s\">\n      <PointData Scalars=\"density\" Vectors=\"velocity\">\n", extent.c_str());
  const std::vector<double>* values[] = {&g.density, &g.velocity, &g.kinetic_stress, &g.contact_stress};
  for (std::size_t k = 0; k < std::size(kFieldArrays); ++k) {
    const FrameArray& a = kFieldArrays[k];
    const std::vector<double>& v = *values[k];
    const auto comps = static_cast<std::size_t>(a.components);
    x.array(a.values, a.name, a.components, n, [&](std::size_t i, int c) { return v[comps * i + static_cast<std::size_t>(c)]; });
  }
  x.text("      </PointData>\n    </Piece>\n  </ImageData>\n");
  x.finish();
  file.commit();
}

}  // namespace

std::string write_fields_vti(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& g, VtkFormat format) {
  const std::string name = fields_name(step, "vti");
  write_fields_to(dir + "/" + name, g, format);
  return name;
}

void write_fields_piece(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& g, int piece,
                        VtkFormat format) {
  if (g.density.empty()) return;
  make_pieces_folder(dir);
  write_fields_to(dir + "/" + fields_piece_name(step, piece), g, format);
}

std::string write_fields_pvti(const std::string& dir, std::uint64_t step, const CoarseGrainedFields& g,
                              const std::vector<GridPiece>& pieces, VtkFormat format) {
  const std::string name = fields_name(step, "pvti");
  AtomicFile file(dir + "/" + name);
  std::FILE* f = file.get();
  const std::array<std::size_t, 3> zero{};
  std::fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PImageData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                  "  <PImageData WholeExtent=\"%s\" GhostLevel=\"0\" Origin=\"%.17g %.17g %.17g\" "
                  "Spacing=\"%.17g %.17g %.17g\">\n    <PPointData Scalars=\"density\" Vectors=\"velocity\">\n",
               extent_of(zero, g.whole).c_str(), g.origin[0], g.origin[1], g.origin[2], g.spacing, g.spacing, g.spacing);
  for (const FrameArray& a : kFieldArrays)
    std::fprintf(f, "      <PDataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\"/>\n", vtk_type(a.values, format),
                 a.name, a.components);
  std::fputs("    </PPointData>\n", f);
  for (std::size_t k = 0; k < pieces.size(); ++k)
    if (pieces[k].dims[0] * pieces[k].dims[1] * pieces[k].dims[2] > 0)
      std::fprintf(f, "    <Piece Extent=\"%s\" Source=\"%s\"/>\n", extent_of(pieces[k].first, pieces[k].dims).c_str(),
                   fields_piece_name(step, static_cast<int>(k)).c_str());
  std::fputs("  </PImageData>\n</VTKFile>\n", f);
  file.commit();
  return name;
}

}  // namespace cascade
