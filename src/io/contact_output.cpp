#include "cascade/io/contact_output.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <numbers>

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

ContactFields contact_fields(const DemSystem::State& state, const std::vector<ContactRecord>& contacts) {
  const Particles& p = state.particles;
  ContactFields f;
  f.stress.assign(p.size(), {});
  f.coordination.assign(p.size(), 0);
  // Each contact adds (x_c − x) ⊗ f to the particle and, for a particle partner, the same with
  // the opposite force and its own lever.
  auto tally = [&](std::size_t s, const Vec3& point, const Vec3& force) {
    const Vec3 r = sub(point, {p.x[s], p.y[s], p.z[s]});
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) f.stress[s][static_cast<std::size_t>(3 * a + b)] += r[a] * force[b];
    ++f.coordination[s];
  };
  for (const ContactRecord& c : contacts) {
    const Vec3 force = add(c.normal_force, c.tangential_force);
    const std::size_t i = slot_of(p, c.id);
    if (i == p.size()) continue;
    tally(i, c.point, force);
    if (c.kind == ContactRecord::Partner::kParticle)
      if (const std::size_t j = slot_of(p, c.partner); j < p.size()) tally(j, c.point, mul(force, -1.0));
  }
  for (std::size_t s = 0; s < p.size(); ++s) {
    const double volume = 4.0 / 3.0 * std::numbers::pi * p.radius[s] * p.radius[s] * p.radius[s];
    for (double& v : f.stress[s]) v /= volume;
  }
  return f;
}

std::string write_contacts(const std::string& dir, const DemSystem::State& state,
                           const std::vector<ContactRecord>& contacts) {
  const Particles& p = state.particles;
  const std::size_t n = contacts.size();
  // Line ends: the particle's centre and the partner's (a particle) or the contact point.
  std::vector<Vec3> ends(2 * n);
  for (std::size_t k = 0; k < n; ++k) {
    const ContactRecord& c = contacts[k];
    const std::size_t i = slot_of(p, c.id);
    ends[2 * k] = i < p.size() ? Vec3{p.x[i], p.y[i], p.z[i]} : c.point;
    ends[2 * k + 1] = c.point;
    if (c.kind == ContactRecord::Partner::kParticle)
      if (const std::size_t j = slot_of(p, c.partner); j < p.size()) ends[2 * k + 1] = {p.x[j], p.y[j], p.z[j]};
  }
  const std::string name = frame_name(state.step, "contacts");
  {
    AtomicFile file(dir + "/" + name);
    std::FILE* f = file.get();
    std::fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    std::fprintf(f, "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"%zu\" "
                    "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", 2 * n, n);
    std::fputs("      <Points>\n", f);
    data_array(f, "Float64", "position", 3, 2 * n, [&](std::FILE* o, std::size_t i, int c) { std::fprintf(o, "%.17g ", ends[i][c]); });
    std::fputs("      </Points>\n      <CellData Scalars=\"normal_force\" Vectors=\"force\">\n", f);
    data_array(f, "UInt32", "id", 1, n, [&](std::FILE* o, std::size_t k, int) { std::fprintf(o, "%u ", contacts[k].id); });
    data_array(f, "Int32", "partner_kind", 1, n, [&](std::FILE* o, std::size_t k, int) {
      std::fprintf(o, "%d ", static_cast<int>(contacts[k].kind));
    });
    data_array(f, "UInt32", "partner", 1, n, [&](std::FILE* o, std::size_t k, int) { std::fprintf(o, "%u ", contacts[k].partner); });
    data_array(f, "Float64", "force", 3, n, [&](std::FILE* o, std::size_t k, int c) {
      std::fprintf(o, "%.9g ", contacts[k].normal_force[c] + contacts[k].tangential_force[c]);
    });
    // Signed: positive pushes the particles apart.
    data_array(f, "Float64", "normal_force", 1, n, [&](std::FILE* o, std::size_t k, int) {
      std::fprintf(o, "%.9g ", -dot(contacts[k].normal_force, contacts[k].normal));
    });
    data_array(f, "Float64", "tangential_force", 3, n, [&](std::FILE* o, std::size_t k, int c) {
      std::fprintf(o, "%.9g ", contacts[k].tangential_force[c]);
    });
    data_array(f, "Float64", "overlap", 1, n, [&](std::FILE* o, std::size_t k, int) { std::fprintf(o, "%.9g ", contacts[k].overlap); });
    std::fputs("      </CellData>\n      <Lines>\n", f);
    data_array(f, "Int64", "connectivity", 1, 2 * n, [&](std::FILE* o, std::size_t i, int) { std::fprintf(o, "%zu ", i); });
    data_array(f, "Int64", "offsets", 1, n, [&](std::FILE* o, std::size_t k, int) { std::fprintf(o, "%zu ", 2 * k + 2); });
    std::fputs("      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n", f);
    file.commit();
  }
  char csv[64];
  std::snprintf(csv, sizeof csv, "contacts_%06" PRIu64 ".csv", state.step);
  AtomicFile file(dir + "/" + csv);
  std::FILE* f = file.get();
  std::fputs("id,partner_kind,partner,x,y,z,nx,ny,nz,normal_force,ftx,fty,ftz,overlap\n", f);
  for (const ContactRecord& c : contacts)
    std::fprintf(f, "%u,%s,%u,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.9g,%.9g,%.9g,%.9g,%.9g\n", c.id, kind_name(c.kind),
                 c.partner, c.point[0], c.point[1], c.point[2], c.normal[0], c.normal[1], c.normal[2],
                 -dot(c.normal_force, c.normal), c.tangential_force[0], c.tangential_force[1], c.tangential_force[2],
                 c.overlap);
  file.commit();
  return name;
}

}  // namespace cascade
