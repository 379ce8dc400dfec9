#pragma once
/// \file DEM with triangulated rigid particles (seed 001): bodies whose shapes are closed
/// triangle meshes, contacts where two surfaces come within the sum of their margins,
/// spring-dashpot forces on the margin overlap with friction, rigid-body rotation by a
/// symplectic splitting. Broad phase: the multilevel grid over bounding spheres; then a
/// per-triangle bounding-sphere pre-check; then the SIMD triangle-distance kernels.
/// docs/mesh-dem.md has the model and its justification.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/dem/contact_law.hpp"
#include "cascade/dem/wall_motion.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/geometry/mesh.hpp"
#include "cascade/grid/multilevel_grid.hpp"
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

class MeshSystem {
 public:
  /// Validates everything (errors name the body, shape, material) and computes the forces.
  MeshSystem(MeshSettings settings, std::vector<MeshShape> shapes, RigidBodies bodies);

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
  void add_force(std::size_t i, const Vec3& f, const Vec3& t) {
    b_.fx[i] += f[0], b_.fy[i] += f[1], b_.fz[i] += f[2];
    b_.tx[i] += t[0], b_.ty[i] += t[1], b_.tz[i] += t[2];
  }

  [[nodiscard]] const RigidBodies& bodies() const { return b_; }
  [[nodiscard]] const std::vector<MeshShape>& shapes() const { return shapes_; }
  [[nodiscard]] const MeshSettings& settings() const { return s_; }
  [[nodiscard]] std::uint64_t step_count() const { return step_; }
  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] double critical_time_step() const { return dt_critical_; }
  [[nodiscard]] MeshStats stats() const { return stats_; }
  [[nodiscard]] const MeshTimings& timings() const { return timings_; }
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
  void set_gravity(const Vec3& g) { s_.gravity = g; }
  void set_active(std::size_t body, bool active);
  [[nodiscard]] bool active(std::size_t body) const { return active_[body] != 0; }
  void set_plane_active(std::size_t wall, bool active);
  /// Whether body i's triangles can move (a free body, a wall with a velocity or a motion).
  [[nodiscard]] bool moves(std::size_t i) const {
    return b_.inv_mass[i] > 0 || motion_of_[i] >= 0 || b_.vx[i] != 0 || b_.vy[i] != 0 || b_.vz[i] != 0;
  }
  /// Whether no active body moves: the world triangles stay as they are.
  [[nodiscard]] bool still() const { return still_; }
  /// Changes whenever the placed triangles may change besides motion (a wall in or out, a restore).
  [[nodiscard]] std::uint64_t layout_version() const { return layout_version_; }
  void set_material(std::size_t index, const Material& m);
  /// Whether body i has a surface velocity (the contacts then add surface_velocity()).
  [[nodiscard]] bool has_surface_velocity(std::size_t i) const {
    return motion_of_[i] >= 0 && surface_[static_cast<std::size_t>(motion_of_[i])];
  }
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
  [[nodiscard]] const std::vector<Contact>& contacts() const { return contacts_; }

  /// The complete dynamic state, forces and contact springs included: restoring it continues
  /// the run bit for bit (checkpoints).
  struct State {
    RigidBodies bodies;
    std::uint64_t step = 0;
    double time = 0;
    double dissipated = 0;  ///< the energy ledger
    std::vector<Contact> contacts;  ///< with their springs
  };
  [[nodiscard]] State state() const { return {b_, step_, time_, stats_.dissipated, contacts_}; }
  /// Replaces the state; throws cascade::Error if it does not fit (other bodies or shapes, a
  /// contact naming no body or wall, a number that is not finite). The forces are the state's.
  void restore(State state);

 private:
  void update_world_triangles();
  // Contacts and forces; `advance`: the springs by dt and the ledger (not for a restore, which
  // only recomputes the statistics of the state it was given).
  void compute_forces(bool advance = true);
  [[nodiscard]] const Contact* previous(const Contact& c, double margin) const;  // the same contact last step
  void set_up_motions();
  void move_walls();
  void pair_contacts(std::uint32_t a, std::uint32_t b, int worker);
  void wall_contacts(std::uint32_t a, int wall, int worker);
  void check_bodies() const;
  [[nodiscard]] double stiffness(double m_star, double margin_sum) const;

  MeshSettings s_;
  std::vector<MeshShape> shapes_;
  RigidBodies b_;
  std::uint64_t step_ = 0;
  double time_ = 0;
  double dt_critical_ = 0;
  MeshStats stats_;
  MeshTimings timings_;
  std::vector<double> damping_;   // dimensionless restitution damping per material pair
  std::vector<double> friction_;  // sliding friction per material pair
  // Prescribed wall motions: per body its index into motions_ (-1: none); per motion its
  // current angular velocity, whether it turns (triangles rotate), whether its surface moves.
  std::vector<std::uint8_t> active_;        // per body: 0 for a wall taken out
  std::vector<std::uint8_t> placed_;        // per body: its world triangles are in place and cannot move
  bool still_ = false;                      // no active body moves
  std::uint64_t layout_version_ = 0;
  void note_layout_change();                // placed_ cleared, still_ recomputed, version bumped
  std::vector<std::uint8_t> plane_active_;  // per plane wall: 0 once taken out
  void compute_coefficients();        // damping_ and friction_ from the materials
  std::vector<std::int32_t> motion_of_;
  std::vector<WallMotion> motions_;
  std::vector<Vec3> spin_;
  std::vector<std::uint8_t> turning_, surface_;

  // World triangles, packed per body: body i owns [tri_begin_[i], tri_begin_[i+1]), padded.
  std::vector<std::size_t> tri_begin_;
  narrowphase::TriangleSoA world_;
  AlignedVector<double> centre_x_, centre_y_, centre_z_;  // world centre of each triangle
  std::vector<std::size_t> vert_begin_;
  AlignedVector<double> vx_, vy_, vz_;  // world vertices per body

  MultilevelGrid grid_;
  AlignedVector<double> reach_;
  std::vector<std::uint32_t> moving_, fixed_;        // body indices
  AlignedVector<double> mx_, my_, mz_, mreach_;      // the moving bodies, for the grid
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> worker_pairs_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_;

  // Per pair (body pairs, then body-wall pairs): its contacts' force and torques.
  struct PairResult {
    double force[3];     // on a
    double torque_a[3], torque_b[3];
    double elastic;
    double max_depth;
    double dissipated;  // with the ledger
    std::uint32_t contacts;
  };
  std::vector<PairResult> results_;
  std::vector<std::pair<std::uint32_t, int>> wall_pairs_;

  struct Scratch {
    narrowphase::TriangleSoA a_tris, b_tris;  // packed triangle pairs of one body pair
    narrowphase::DistanceSoA out;
    AlignedVector<double> point_distance;
    std::vector<std::uint32_t> a_sel, b_sel;
    std::vector<Contact> raw, merged;
    std::vector<Contact> contacts;  // this worker's merged contacts, all its pairs
    std::uint64_t triangle_pairs = 0;
    double pre_check = 0, triangles = 0;
  };
  std::vector<Scratch> scratch_;
  std::vector<Contact> contacts_, previous_;  // this step's; the last step's, sorted by pair
};

}  // namespace cascade
