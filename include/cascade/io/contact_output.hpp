#pragma once
/// \file Output for analysis from the contacts of a frame ([output] contacts, stress; formats in
/// docs/output.md): every contact as a VTK line (force chains in ParaView) and a CSV row, and per
/// particle the Love–Weber stress σ = (1/V) Σ_c (x_c − x) ⊗ f_c and the coordination number.

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "cascade/io/vtk_format.hpp"

#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/sphere_body_contacts.hpp"

namespace cascade {

using ContactRecord = DemSystem::ContactRecord;

/// The sphere–body contacts of a World as records (partner kind kBody, the body's id).
[[nodiscard]] std::vector<ContactRecord> body_contact_records(const std::vector<SphereBodyContacts::Contact>& contacts,
                                                              const RigidBodies& bodies);

/// A domain's periodic axes: a lever between a contact point (it sits by the lower id's centre)
/// and a partner's wrapped centre is taken at its minimum image, as the forces take it.
struct PeriodicAxes {
  std::array<double, 3> period{};  ///< the domain's extent on a periodic axis, 0 elsewhere
  [[nodiscard]] static PeriodicAxes of(const DemSettings& s) {
    PeriodicAxes p;
    for (int a = 0; a < 3; ++a) p.period[a] = s.periodic[a] ? s.domain.max[a] - s.domain.min[a] : 0.0;
    return p;
  }
  [[nodiscard]] Vec3 nearest(Vec3 d) const {
    for (int a = 0; a < 3; ++a)
      if (period[a] > 0) d[a] -= period[a] * std::nearbyint(d[a] / period[a]);
    return d;
  }
};

/// Per particle of `state` (its order): stress (row-major 3 × 3 [Pa]; tension positive, so the
/// pressure is −trace / 3) over the particle's own volume, and its number of contacts. A
/// contact counts for each of its particles `state` holds, in the order of `contacts` (those of
/// one process's particles give them the values the whole state gives).
struct ContactFields {
  std::vector<std::array<double, 9>> stress;
  std::vector<std::uint32_t> coordination;
};
[[nodiscard]] ContactFields contact_fields(const DemSystem::State& state, const std::vector<ContactRecord>& contacts,
                                           const PeriodicAxes& periodic = {});

/// DIR/contacts_NNNNNN.vtp (a line per contact from the particle's centre to its partner's, or to
/// the contact point for a wall or a body; cell data id, partner_kind, partner, force,
/// normal_force, tangential_force, overlap) and DIR/contacts_NNNNNN.csv; returns the .vtp name.
std::string write_contacts(const std::string& dir, const DemSystem::State& state,
                           const std::vector<ContactRecord>& contacts, VtkFormat format = VtkFormat::binary);

/// Under several processes, each writes its own contacts (DemSystem::local_contact_records;
/// `here`: its particles with their ghosts, for the lines' ends) as
/// DIR/pieces/contacts_NNNNNN_pK.vtp and .csv; then, once every piece is in place, the first
/// writes DIR/contacts_NNNNNN.pvtp naming the pieces and DIR/contacts_NNNNNN.csv — the pieces'
/// rows merged into the order one process writes (their CSV pieces removed); returns the
/// .pvtp's name. cascade::Error naming a piece that is missing.
void write_contacts_piece(const std::string& dir, std::uint64_t step, const Particles& here,
                          const std::vector<ContactRecord>& contacts, int piece, VtkFormat format = VtkFormat::binary);
std::string write_contacts_pvtp(const std::string& dir, std::uint64_t step, int pieces,
                                VtkFormat format = VtkFormat::binary);

}  // namespace cascade
