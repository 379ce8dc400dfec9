#pragma once
/// \file Contacts between the spheres of a DemSystem and the triangulated bodies of a
/// MeshSystem (rigid mesh particles and mesh walls): the sphere contact law of
/// contact_model.hpp at the closest point of each body's surface grown by its margin ε.
/// docs/world.md has the margin rule, the feature rule that counts a contact once however many
/// triangles see it, and the validation.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"

namespace cascade {

class SphereBodyEngine;

class SphereBodyContacts {
 public:
  SphereBodyContacts();
  SphereBodyContacts(SphereBodyContacts&&) noexcept;
  SphereBodyContacts& operator=(SphereBodyContacts&&) noexcept;
  ~SphereBodyContacts();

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
  [[nodiscard]] const std::vector<Contact>& contacts() const;

  struct Stats {
    std::size_t contacts = 0;
    double elastic = 0, max_overlap = 0;
    double dissipated = 0;  ///< since the run began, with the spheres' energy ledger [J]
  };
  [[nodiscard]] Stats stats() const;
  /// With the energy ledger: the power body i's surface velocity (a belt) delivered to the
  /// spheres in the last add_forces, Σ F·u over its contacts [W] (MeshSystem::power leaves it out).
  [[nodiscard]] double surface_power(std::size_t body) const;

  /// The springs are the whole state (checkpoints): restoring the contacts of a state continues
  /// a run bit for bit; `dissipated`: the ledger's value then. Throws cascade::Error for a
  /// spring that is not finite.
  void restore(std::vector<Contact> contacts, double dissipated = 0.0);
  /// The contacts (and springs) of these spheres dropped: the next add_forces starts theirs
  /// afresh (spheres placed elsewhere between steps).
  void forget(std::span<const std::uint32_t> spheres);

 private:
  std::unique_ptr<SphereBodyEngine> e_;  // src/dem/sphere_body_engine.hpp
};

}  // namespace cascade
