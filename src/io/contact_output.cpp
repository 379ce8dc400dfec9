#include "cascade/io/contact_output.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>

#include "cascade/core/atomic_file.hpp"
#include "output_files.hpp"

namespace cascade {

using namespace io_detail;

namespace {

// The slot of particle `id` in a state (ids ascending), or none.
std::size_t slot_of(const Particles& p, std::uint32_t id) {
  const auto it = std::lower_bound(p.id.begin(), p.id.end(), id);
  return it != p.id.end() && *it == id ? static_cast<std::size_t>(it - p.id.begin()) : p.size();
}

constexpr const char* kContactCsvHeader = "id,partner_kind,partner,x,y,z,nx,ny,nz,normal_force,ftx,fty,ftz,overlap\n";

const char* kind_name(ContactRecord::Partner k) {
  return k == ContactRecord::Partner::kParticle ? "particle" : k == ContactRecord::Partner::kPlane ? "plane" : "body";
}

}  // namespace

std::vector<ContactRecord> body_contact_records(const std::vector<SphereBodyContacts::Contact>& contacts,
                                                const RigidBodies& bodies) {
  std::vector<ContactRecord> out;
  out.reserve(contacts.size());
  for (const SphereBodyContacts::Contact& c : contacts) {
    ContactRecord r;
    r.id = c.sphere;
    r.kind = ContactRecord::Partner::kBody;
    r.partner = bodies.id[c.body];
    r.normal = c.normal;
    r.overlap = c.overlap;
    r.point = c.point;
    r.normal_force = mul(c.normal, dot(c.force, c.normal));
    r.tangential_force = sub(c.force, r.normal_force);
    out.push_back(r);
  }
  return out;
}

ContactFields contact_fields(const DemSystem::State& state, const std::vector<ContactRecord>& contacts,
                             const PeriodicAxes& periodic) {
  const Particles& p = state.particles;
  ContactFields f;
  f.stress.assign(p.size(), {});
  f.coordination.assign(p.size(), 0);
  // Each contact adds (x_c − x) ⊗ f to the particle and, for a particle partner, the same with
  // the opposite force and its own lever.
  auto tally = [&](std::size_t s, const Vec3& point, const Vec3& force) {
    const Vec3 r = periodic.nearest(sub(point, {p.x[s], p.y[s], p.z[s]}));
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) f.stress[s][static_cast<std::size_t>(3 * a + b)] += r[a] * force[b];
    ++f.coordination[s];
  };
  for (const ContactRecord& c : contacts) {
    const Vec3 force = add(c.normal_force, c.tangential_force);
    if (const std::size_t i = slot_of(p, c.id); i < p.size()) tally(i, c.point, force);
    if (c.kind == ContactRecord::Partner::kParticle)
      if (const std::size_t j = slot_of(p, c.partner); j < p.size()) tally(j, c.point, mul(force, -1.0));
  }
  for (std::size_t s = 0; s < p.size(); ++s) {
    const double volume = 4.0 / 3.0 * std::numbers::pi * p.radius[s] * p.radius[s] * p.radius[s];
    for (double& v : f.stress[s]) v /= volume;
  }
  return f;
}

namespace {

// The cell arrays of a contacts file, in order (the .pvtp declares them).
constexpr FrameArray kContactArrays[] = {
    {VtkValues::u32, "id", 1},             {VtkValues::i32, "partner_kind", 1},         {VtkValues::u32, "partner", 1},
    {VtkValues::field, "force", 3},        {VtkValues::field, "normal_force", 1},
    {VtkValues::field, "tangential_force", 3}, {VtkValues::field, "overlap", 1}};

// One set of contacts as a .vtp (a line per contact from the particle's centre to its partner's,
// or to the contact point for a wall or a body; `centre(id)` a particle's position where known)
// and a .csv, each written whole.
template <class Centre>
void write_contact_files(const std::string& vtp, const std::string& csv, const std::vector<ContactRecord>& contacts,
                         Centre centre, VtkFormat format) {
  const std::size_t n = contacts.size();
  std::vector<Vec3> ends(2 * n);
  for (std::size_t k = 0; k < n; ++k) {
    const ContactRecord& c = contacts[k];
    ends[2 * k] = centre(c.id).value_or(c.point);
    ends[2 * k + 1] = c.kind == ContactRecord::Partner::kParticle ? centre(c.partner).value_or(c.point) : c.point;
  }
  {
    AtomicFile file(vtp);
    VtkXmlFile x(file.get(), format, "PolyData");
    std::fprintf(x.file(), "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"%zu\" "
                           "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", 2 * n, n);
    x.text("      <Points>\n");
    x.array(VtkValues::position, "position", 3, 2 * n, [&](std::size_t i, int c) { return ends[i][c]; });
    x.text("      </Points>\n      <CellData Scalars=\"normal_force\" Vectors=\"force\">\n");
    x.array(VtkValues::u32, "id", 1, n, [&](std::size_t k, int) { return contacts[k].id; });
    x.array(VtkValues::i32, "partner_kind", 1, n, [&](std::size_t k, int) { return static_cast<int>(contacts[k].kind); });
    x.array(VtkValues::u32, "partner", 1, n, [&](std::size_t k, int) { return contacts[k].partner; });
    x.array(VtkValues::field, "force", 3, n,
            [&](std::size_t k, int c) { return contacts[k].normal_force[c] + contacts[k].tangential_force[c]; });
    // Signed: positive pushes the particles apart.
    x.array(VtkValues::field, "normal_force", 1, n,
            [&](std::size_t k, int) { return -dot(contacts[k].normal_force, contacts[k].normal); });
    x.array(VtkValues::field, "tangential_force", 3, n, [&](std::size_t k, int c) { return contacts[k].tangential_force[c]; });
    x.array(VtkValues::field, "overlap", 1, n, [&](std::size_t k, int) { return contacts[k].overlap; });
    x.text("      </CellData>\n      <Lines>\n");
    x.array(VtkValues::i64, "connectivity", 1, 2 * n, [&](std::size_t i, int) { return std::int64_t(i); });
    x.array(VtkValues::i64, "offsets", 1, n, [&](std::size_t k, int) { return std::int64_t(2 * k + 2); });
    x.text("      </Lines>\n    </Piece>\n  </PolyData>\n");
    x.finish();
    file.commit();
  }
  AtomicFile file(csv);
  std::FILE* f = file.get();
  std::fputs(kContactCsvHeader, f);
  for (const ContactRecord& c : contacts)
    std::fprintf(f, "%u,%s,%u,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.9g,%.9g,%.9g,%.9g,%.9g\n", c.id, kind_name(c.kind),
                 c.partner, c.point[0], c.point[1], c.point[2], c.normal[0], c.normal[1], c.normal[2],
                 -dot(c.normal_force, c.normal), c.tangential_force[0], c.tangential_force[1], c.tangential_force[2],
                 c.overlap);
  file.commit();
}

std::string contacts_name(std::uint64_t step, const char* extension) {
  char name[64];
  std::snprintf(name, sizeof name, "contacts_%06" PRIu64 ".%s", step, extension);
  return name;
}
std::string contacts_piece_name(std::uint64_t step, int piece, const char* extension) {
  char name[96];
  std::snprintf(name, sizeof name, "pieces/contacts_%06" PRIu64 "_p%d.%s", step, piece, extension);
  return name;
}

// The sort key of a contacts CSV row (id, partner kind, partner), read from its first fields.
struct RowKey {
  std::uint32_t id = 0;
  int kind = 0;
  std::uint32_t partner = 0;
  auto operator<=>(const RowKey&) const = default;
};
RowKey row_key(const std::string& row, const std::string& file) {
  RowKey k;
  char kind[16] = {};
  unsigned id = 0, partner = 0;
  if (std::sscanf(row.c_str(), "%u,%15[a-z],%u,", &id, kind, &partner) != 3)
    throw Error(file + ": a contacts row that does not start with id,partner_kind,partner: " + row.substr(0, 60));
  k.id = id, k.partner = partner;
  k.kind = std::string(kind) == "particle" ? 0 : std::string(kind) == "plane" ? 1 : 2;
  return k;
}

}  // namespace

std::string write_contacts(const std::string& dir, const DemSystem::State& state,
                           const std::vector<ContactRecord>& contacts, VtkFormat format) {
  const Particles& p = state.particles;
  const std::string name = contacts_name(state.step, "vtp");
  write_contact_files(dir + "/" + name, dir + "/" + contacts_name(state.step, "csv"), contacts,
                      [&](std::uint32_t id) -> std::optional<Vec3> {
                        const std::size_t i = slot_of(p, id);
                        if (i == p.size()) return std::nullopt;
                        return Vec3{p.x[i], p.y[i], p.z[i]};
                      }, format);
  return name;
}

void write_contacts_piece(const std::string& dir, std::uint64_t step, const Particles& here,
                          const std::vector<ContactRecord>& contacts, int piece, VtkFormat format) {
  make_pieces_folder(dir);
  write_contact_files(dir + "/" + contacts_piece_name(step, piece, "vtp"), dir + "/" + contacts_piece_name(step, piece, "csv"),
                      contacts, CentresById(here), format);
}

std::string write_contacts_pvtp(const std::string& dir, std::uint64_t step, int pieces, VtkFormat format) {
  // The pieces' rows merged in (id, partner kind, partner) order: the one-process CSV.
  {
    std::vector<std::ifstream> in(static_cast<std::size_t>(pieces));
    std::vector<std::string> row(in.size()), file(in.size());
    std::vector<bool> live(in.size());
    std::vector<RowKey> key(in.size());
    for (std::size_t k = 0; k < in.size(); ++k) {
      file[k] = dir + "/" + contacts_piece_name(step, static_cast<int>(k), "csv");
      in[k].open(file[k]);
      std::string header;
      if (!in[k] || !std::getline(in[k], header)) throw Error(file[k] + ": the contacts of a process are missing");
      live[k] = static_cast<bool>(std::getline(in[k], row[k]));
      if (live[k]) key[k] = row_key(row[k], file[k]);
    }
    AtomicFile out(dir + "/" + contacts_name(step, "csv"));
    std::FILE* f = out.get();
    std::fputs(kContactCsvHeader, f);
    for (;;) {
      std::size_t best = in.size();
      for (std::size_t k = 0; k < in.size(); ++k)
        if (live[k] && (best == in.size() || key[k] < key[best])) best = k;
      if (best == in.size()) break;
      std::fputs(row[best].c_str(), f);
      std::fputc('\n', f);
      live[best] = static_cast<bool>(std::getline(in[best], row[best]));
      if (live[best]) key[best] = row_key(row[best], file[best]);
    }
    out.commit();
    std::error_code ignored;  // (a piece left behind is only clutter)
    for (const std::string& name : file) std::filesystem::remove(name, ignored);
  }
  const std::string name = contacts_name(step, "pvtp");
  std::vector<std::string> sources;
  for (int k = 0; k < pieces; ++k) sources.push_back(contacts_piece_name(step, k, "vtp"));
  write_pvtp_index(dir + "/" + name, "PCellData", "Scalars=\"normal_force\" Vectors=\"force\"", kContactArrays, sources, format);
  return name;
}

}  // namespace cascade
