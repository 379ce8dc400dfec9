#pragma once
/// \file Contacts between the spheres of a DemSystem and the triangulated bodies of a
/// MeshSystem (rigid mesh particles and mesh walls): the sphere contact law of
/// contact_model.hpp at the closest point of each body's surface grown by its margin ε.
/// docs/world.md has the margin rule, the feature rule that counts a contact once however many
/// triangles see it, and the validation.

#include <cstdint>
#include <span>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/grid/box_bins.hpp"
#include "cascade/narrowphase/point_triangle.hpp"

namespace cascade {

class SphereBodyContacts {
 public:
  /// Finds the contacts of the current positions and adds their forces to both systems (call
  /// between their start_step() and finish_step()); advances the contacts' tangential springs
  /// by dt. The law and the pair coefficients are the spheres' (both groups index one list of
  /// materials). Allocates nothing once its buffers have grown.
  void add_forces(DemSystem& spheres, MeshSystem& bodies, double dt);

  /// One contact of the last add_forces, in the order forces were summed (by sphere id, body,
  /// triangle): the sphere's id, the body's index, the contact point (on the sphere, r along
  /// n), the unit normal from the sphere towards the body, the overlap and the spring.
  struct Contact {
    std::uint32_t sphere = 0, body = 0, triangle = 0;  ///< triangle: the one (of the body's shape) that gave it
    Vec3 point{}, normal{};
    double overlap = 0;
    Vec3 spring{};
    Vec3 force{};  ///< on the sphere (output; not in checkpoints: zero after a restore until the next step)
  };
  [[nodiscard]] const std::vector<Contact>& contacts() const { return contacts_; }

  struct Stats {
    std::size_t contacts = 0;
    double elastic = 0, max_overlap = 0;
    double dissipated = 0;  ///< since the run began, with the spheres' energy ledger [J]
  };
  [[nodiscard]] Stats stats() const { return stats_; }
  /// With the energy ledger: the power body i's surface velocity (a belt) delivered to the
  /// spheres in the last add_forces, Σ F·u over its contacts [W] (MeshSystem::power leaves it out).
  [[nodiscard]] double surface_power(std::size_t body) const {
    return body < surface_power_.size() ? surface_power_[body] : 0.0;
  }

  /// The springs are the whole state (checkpoints): restoring the contacts of a state continues
  /// a run bit for bit; `dissipated`: the ledger's value then. Throws cascade::Error for a
  /// spring that is not finite.
  void restore(std::vector<Contact> contacts, double dissipated = 0.0);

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
  void place_triangles(const MeshSystem& bodies);
  // The triangles (indices into the placed ones) the sphere in `slot`, grown by `extra`,
  // reaches: from the bins, into `out`.
  void reachable(const DemSystem& spheres, std::size_t slot, double extra, std::vector<std::uint32_t>& out,
                 const MeshSystem& bodies) const;
  void build_candidates(const DemSystem& spheres, const MeshSystem& bodies);
  void sphere_contacts(const DemSystem& spheres, const MeshSystem& bodies, std::size_t slot,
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
  std::vector<std::vector<std::uint32_t>> reach_scratch_;  // per worker

  std::vector<std::vector<Candidate>> near_;     // per worker
  std::vector<std::vector<Found>> found_;        // per worker
  std::vector<Found> merged_;                    // all workers', sorted
  std::vector<Contact> contacts_, previous_;     // this step's and the last step's, sorted
  Stats stats_;
  std::vector<double> surface_power_;  // per body, with the ledger
};

}  // namespace cascade
