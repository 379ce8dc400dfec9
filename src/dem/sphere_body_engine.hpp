#pragma once
/// \file The inside of SphereBodyContacts (include/cascade/dem/sphere_body_contacts.hpp hands
/// every call to it): the placed triangles and their bins, the candidate lists kept between
/// rebuilds, the per-worker scratch and the contacts of this and the last step. Its members
/// are defined in sphere_body_contacts.cpp. Internal to src/dem.

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/dem/sphere_body_contacts.hpp"
#include "dem_engine.hpp"
#include "mesh_engine.hpp"
#include "cascade/grid/box_bins.hpp"
#include "cascade/narrowphase/point_triangle.hpp"

namespace cascade {

class SphereBodyEngine {
 public:
  // SphereBodyContacts' interface (its header documents each call), on the groups' engines:
  // the coupling calls their accessors per contact, which inline there.
  void add_forces(DemEngine& spheres, MeshEngine& bodies, double dt);
  using Contact = SphereBodyContacts::Contact;
  [[nodiscard]] const std::vector<Contact>& contacts() const { return contacts_; }
  using Stats = SphereBodyContacts::Stats;
  [[nodiscard]] Stats stats() const { return stats_; }
  [[nodiscard]] double surface_power(std::size_t body) const {
    return body < surface_power_.size() ? surface_power_[body] : 0.0;
  }
  void restore(std::vector<Contact> contacts, double dissipated);
  void forget(std::span<const std::uint32_t> spheres) {
    std::erase_if(contacts_, [&](const Contact& c) { return std::find(spheres.begin(), spheres.end(), c.sphere) != spheres.end(); });
  }

 private:
  struct Candidate {  // a triangle within reach of a sphere
    std::uint32_t body, triangle;
    narrowphase::TriangleFeature feature;
    std::uint32_t u, v;  // the feature's shape vertices: an edge (u < v), a vertex (u = v); a face: unused
    Vec3 closest;
    double distance;
  };
  struct Found {     // a contact and its sphere's storage slot
    Contact contact;
    std::uint32_t slot;
  };
  void place_triangles(const MeshEngine& bodies);
  // The triangles (indices into the placed ones) the sphere in `slot`, grown by `extra`,
  // reaches: from the bins, into `out`.
  void reachable(const DemEngine& spheres, std::size_t slot, double extra, std::vector<std::uint32_t>& out,
                 const MeshEngine& bodies) const;
  void build_candidates(const DemEngine& spheres, const MeshEngine& bodies);
  void sphere_contacts(const DemEngine& spheres, const MeshEngine& bodies, std::size_t slot,
                       std::span<const std::uint32_t> triangles, std::vector<Candidate>& near,
                       std::vector<Found>& out) const;
  [[nodiscard]] const Contact* previous(const Contact& c) const;  // the same contact last step, if any
  [[nodiscard]] bool vertices_within(double distance) const;  // every vertex within `distance` of found_*

  // World triangles of every body: vertices, owner, index in its shape, bounding sphere grown
  // by the owner's margin.
  AlignedVector<double> ax_, ay_, az_, bx_, by_, bz_, cx_, cy_, cz_;
  AlignedVector<double> centre_x_, centre_y_, centre_z_, reach_;
  std::vector<std::uint32_t> tri_body_, tri_index_;
  // Each triangle's box (grown by its body's margin) now, and as binned: grown further by the
  // largest sphere radius and two skins, so that a sphere's centre cell lists every triangle
  // within its candidates' reach. The bins serve the candidates' builds while every triangle's
  // box grown by the radius and one skin stays inside its binned box, for the layout and the
  // reach they were built for.
  AlignedVector<double> lo_x_, lo_y_, lo_z_, hi_x_, hi_y_, hi_z_;
  AlignedVector<double> bin_lo_x_, bin_lo_y_, bin_lo_z_, bin_hi_x_, bin_hi_y_, bin_hi_z_;
  BoxBins bins_;
  bool placed_still_ = false;  // the triangles were placed while every body was still
  bool cached_ = false;
  std::uint64_t cached_layout_ = 0;
  double cached_reach_ = -1;

  // Per sphere slot, the triangles within its reach plus the spheres' skin when they were found,
  // CSR; valid for that list version (no sphere moves half a skin before the next), layout and
  // reach, while no vertex has moved half a skin from where it was then (found_*).
  std::vector<std::uint32_t> candidate_begin_, candidates_;
  AlignedVector<double> found_ax_, found_ay_, found_az_, found_bx_, found_by_, found_bz_, found_cx_, found_cy_, found_cz_;
  std::uint64_t candidates_version_ = 0, candidates_layout_ = 0;
  double candidates_reach_ = -1;
  bool candidates_ok_ = false;
  std::vector<PerWorker<std::vector<std::uint32_t>>> reach_scratch_;

  std::vector<PerWorker<std::vector<Candidate>>> near_;
  std::vector<PerWorker<std::vector<Found>>> found_;
  std::vector<Found> merged_;                    // all workers', sorted
  std::vector<Contact> contacts_, previous_;     // this step's and the last step's, sorted
  Stats stats_;
  std::vector<double> surface_power_;  // per body, with the ledger
};

}  // namespace cascade
