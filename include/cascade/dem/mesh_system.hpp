#pragma once
/// \file DEM with triangulated rigid particles (seed 001): bodies whose shapes are closed
/// triangle meshes, contacts where two surfaces come within the sum of their margins,
/// spring-dashpot forces on the margin overlap with friction, rigid-body rotation by a
/// symplectic splitting. Broad phase: the multilevel grid over bounding spheres; then a
/// per-triangle bounding-sphere pre-check; then the SIMD triangle-distance kernels.
/// docs/mesh-dem.md has the model and its justification.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/wall_motion.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/geometry/mesh.hpp"
#include "cascade/narrowphase/triangle_distance.hpp"

namespace cascade {

/// A particle shape: a closed mesh in its body frame (centroid at the origin, principal axes
/// along x, y, z) with its unit-density mass properties and its contact margin ε.
struct MeshShape {
  std::string name;
  geometry::TriangleMesh mesh;      ///< body frame
  double volume = 0;
  geometry::Vec3 moments{};         ///< principal moments of inertia per unit density
  double radius = 0;                ///< bounding radius about the centroid
  double margin = 0;                ///< ε: surfaces closer than ε_A + ε_B are in contact
  std::vector<geometry::Vec3> triangle_centre;  ///< body frame, one per triangle
  std::vector<double> triangle_radius;          ///< bounding radius of each triangle
  /// A fixed boundary (mesh wall): need not be closed; no mass properties.
  bool wall = false;
  /// Rotation from the body frame to the frame the mesh was given in (w, x, y, z): a body
  /// placed with orientation q shows the mesh as given, turned by q about its centroid.
  std::array<double, 4> body_to_mesh{1, 0, 0, 0};

  /// A particle shape from a mesh in any frame: validates it (closed, outward; errors name
  /// `name` and the triangle), moves it to its body frame, computes its properties.
  static MeshShape particle(std::string name, const geometry::TriangleMesh& mesh, double margin);
  /// A wall shape: the mesh as given (world frame), no checks of closedness.
  static MeshShape boundary(std::string name, const geometry::TriangleMesh& mesh, double margin);
};

/// Rigid bodies, structure of arrays. Orientation q = (w, x, y, z) maps body to world;
/// `l*` is the angular momentum in the world frame.
struct RigidBodies {
  AlignedVector<double> x, y, z, vx, vy, vz;
  AlignedVector<double> qw, qx, qy, qz, lx, ly, lz;
  AlignedVector<double> fx, fy, fz, tx, ty, tz;  ///< force and torque (last evaluation)
  AlignedVector<double> mass, inv_mass;          ///< inv_mass 0: a fixed body (wall)
  AlignedVector<double> i1, i2, i3;              ///< principal moments of inertia
  std::vector<std::uint32_t> id;
  std::vector<std::int32_t> shape, material;
  [[nodiscard]] std::size_t size() const { return x.size(); }
  /// Appends a body of shape `s` with its centroid at `position`, the mesh turned by
  /// `orientation` (a quaternion w, x, y, z; normalised here) from the frame it was given in;
  /// mass from the material's density. A wall shape keeps the mesh's own coordinates shifted
  /// by `position`, is fixed and moves with `velocity`; its material may be null (rigid).
  void add(std::uint32_t id, const MeshShape& s, int shape_index, const Material* m, int material_index,
           Vec3 position, std::array<double, 4> orientation, Vec3 velocity, Vec3 spin);
};

/// A wall's prescribed motion, for the body with this id.
struct WallMotionOf {
  std::uint32_t body_id = 0;
  WallMotion motion;
};

struct MeshSettings {
  double dt = 0;
  Vec3 gravity{0, 0, 0};
  std::vector<Material> materials;
  std::vector<Wall> walls;          ///< planes
  Box domain;
  /// Normal stiffness [N/m] of every contact; 0: derived per pair so that an impact at
  /// `characteristic_speed` uses half the margin: k = m* (v_c / (½(ε_A + ε_B)))².
  double normal_stiffness = 0;
  double characteristic_speed = 1.0;
  bool allow_large_dt = false;
  double max_speed = 1e4;
  /// Triangle distances: exact by default (its SIMD kernel is as fast as the penalty method
  /// here and never needs a fallback; docs/narrowphase.md).
  narrowphase::Method method = narrowphase::Method::kExact;
  /// Prescribed motions of walls (fixed bodies) by body id; a wall without one moves with its
  /// constant velocity. A wall that turns is moved to its axis point: its position (bodies().x)
  /// is then the axis point's, and its torque is taken about it.
  std::vector<WallMotionOf> wall_motions;
  /// Keep the energy ledger: what body contacts dissipate (MeshStats::dissipated).
  bool energy_ledger = false;
  /// The tangential spring's stiffness over the normal one (the contact law's k_t / k_n).
  double tangential_ratio = 2.0 / 7.0;
};

struct MeshStats {
  double kinetic = 0, rotational = 0, potential = 0, elastic = 0;
  std::size_t contacts = 0;   ///< merged contact points
  double max_overlap = 0;     ///< deepest ε_A + ε_B − d
  /// With the energy ledger: what the body contacts (pairs and planes) have dissipated since
  /// the run began [J] — the dashpot and the friction.
  double dissipated = 0;
};

/// Where a step's contact detection spends its time (seconds, summed over steps).
struct MeshTimings {
  double broad_phase = 0;       ///< multilevel grid over the bounding spheres
  double pre_check = 0;         ///< per-triangle bounding spheres against the other body
  double triangles = 0;         ///< triangle-pair distances, contacts, forces
  std::uint64_t body_pairs = 0;       ///< bounding spheres overlapping (summed over steps)
  std::uint64_t triangle_pairs = 0;   ///< triangle pairs whose distance was computed
};

class MeshEngine;

class MeshSystem {
 public:
  /// Validates everything (errors name the body, shape, material) and computes the forces.
  MeshSystem(MeshSettings settings, std::vector<MeshShape> shapes, RigidBodies bodies);
  MeshSystem(const MeshSystem& other);  ///< an independent copy
  MeshSystem& operator=(const MeshSystem& other);
  MeshSystem(MeshSystem&&) noexcept;
  MeshSystem& operator=(MeshSystem&&) noexcept;
  ~MeshSystem();

  /// One step: velocity Verlet for translation, the symplectic splitting of Dullweber,
  /// Leimkuhler & McLachlan (1997) for rotation. Throws cascade::Error naming the body and the
  /// step when a body leaves the domain or blows up.
  void step();

  /// One step in two phases, for a World that adds forces of other groups: start_step() kicks
  /// half, drifts, places the triangles and computes the bodies' own forces (gravity included);
  /// the caller adds its forces with add_force(); finish_step() kicks the other half and checks.
  /// start_step() + finish_step() is step().
  void start_step();
  void finish_step();
  /// Adds a force and a torque (world frame, about the centroid) to body i's (moving bodies;
  /// on a fixed one they are recorded but move nothing).
  void add_force(std::size_t i, const Vec3& f, const Vec3& t);

  [[nodiscard]] const RigidBodies& bodies() const;
  [[nodiscard]] const std::vector<MeshShape>& shapes() const;
  [[nodiscard]] const MeshSettings& settings() const;
  [[nodiscard]] std::uint64_t step_count() const;
  [[nodiscard]] double time() const;
  [[nodiscard]] double critical_time_step() const;
  [[nodiscard]] MeshStats stats() const;
  [[nodiscard]] const MeshTimings& timings() const;
  /// World-frame vertex k of body i.
  [[nodiscard]] Vec3 world_vertex(std::size_t i, std::size_t k) const;
  /// Angular velocity of body i in the world frame (a wall's prescribed one).
  [[nodiscard]] Vec3 angular_velocity(std::size_t i) const;
  /// The power [W] body i's rigid motion delivers to what touches it: −(F·v + T·ω), F and T the
  /// force and torque on it (about its position) of the last step, v and ω its velocity and
  /// angular velocity (a surface velocity's part is not in it).
  [[nodiscard]] double power(std::size_t i) const;
  /// A wall's surface velocity (WallMotion::surface_velocity) in the plane normal to `normal`:
  /// what a contact there feels besides the wall's rigid motion; zero for other bodies.
  [[nodiscard]] Vec3 surface_velocity(std::size_t i, const Vec3& normal) const;
  /// Staged runs, between steps: gravity from now on; a wall (fixed body) taken out (no
  /// contacts, not in the frames) or put back; a material's friction and restitution.
  void set_gravity(const Vec3& g);
  void set_active(std::size_t body, bool active);
  [[nodiscard]] bool active(std::size_t body) const;
  void set_plane_active(std::size_t wall, bool active);
  /// Whether body i's triangles can move (a free body, a wall with a velocity or a motion).
  [[nodiscard]] bool moves(std::size_t i) const;
  /// Whether no active body moves: the world triangles stay as they are.
  [[nodiscard]] bool still() const;
  /// Changes whenever the placed triangles may change besides motion (a wall in or out, a restore).
  [[nodiscard]] std::uint64_t layout_version() const;
  void set_material(std::size_t index, const Material& m);
  /// Whether body i has a surface velocity (the contacts then add surface_velocity()).
  [[nodiscard]] bool has_surface_velocity(std::size_t i) const;
  /// Total linear and angular momentum (about the origin) of the moving bodies.
  [[nodiscard]] std::array<Vec3, 2> momentum() const;

  /// One contact point after merging: its pair, point, normal and depth, and the tangential
  /// spring it carries from step to step (a contact of the last step of the same pair within
  /// the pair's margin is the same contact; docs/mesh-dem.md).
  struct Contact {
    std::uint32_t a, b;   ///< body indices; b = UINT32_MAX - wall for a plane wall
    Vec3 point, normal;   ///< normal from b to a
    double depth;
    Vec3 spring{};        ///< b's tangential displacement relative to a (contact_model.hpp)
  };
  [[nodiscard]] const std::vector<Contact>& contacts() const;

  /// The complete dynamic state, forces and contact springs included: restoring it continues
  /// the run bit for bit (checkpoints).
  struct State {
    RigidBodies bodies;
    std::uint64_t step = 0;
    double time = 0;
    double dissipated = 0;  ///< the energy ledger
    std::vector<Contact> contacts;  ///< with their springs
  };
  [[nodiscard]] State state() const;
  /// Replaces the state; throws cascade::Error if it does not fit (other bodies or shapes, a
  /// contact naming no body or wall, a number that is not finite). The forces are the state's.
  void restore(State state);


 private:
  friend class SphereBodyContacts;  // hands the engines to its own (src/dem)
  std::unique_ptr<MeshEngine> e_;  // src/dem/mesh_engine.hpp
};

}  // namespace cascade
