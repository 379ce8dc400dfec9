#pragma once
/// \file The inside of MeshSystem (include/cascade/dem/mesh_system.hpp hands every call to it):
/// the placed world triangles, the grid over bounding spheres, the pairs, the per-worker
/// scratch and the contacts with their springs. Its members are defined in mesh_system.cpp and
/// mesh_contacts.cpp. Internal to src/dem.

#include <array>
#include <cstdint>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/grid/multilevel_grid.hpp"
#include "cascade/narrowphase/triangle_distance.hpp"

namespace cascade {

class MeshEngine {
 public:
  // MeshSystem's interface (its header documents each call).
  MeshEngine(MeshSettings settings, std::vector<MeshShape> shapes, RigidBodies bodies);
  void step();
  void start_step();
  void finish_step();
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
  [[nodiscard]] Vec3 world_vertex(std::size_t i, std::size_t k) const;
  [[nodiscard]] Vec3 angular_velocity(std::size_t i) const;
  [[nodiscard]] double power(std::size_t i) const;
  [[nodiscard]] Vec3 surface_velocity(std::size_t i, const Vec3& normal) const;
  void set_gravity(const Vec3& g) { s_.gravity = g; }
  void set_active(std::size_t body, bool active);
  [[nodiscard]] bool active(std::size_t body) const { return active_[body] != 0; }
  void set_plane_active(std::size_t wall, bool active);
  [[nodiscard]] bool moves(std::size_t i) const {
    return b_.inv_mass[i] > 0 || motion_of_[i] >= 0 || b_.vx[i] != 0 || b_.vy[i] != 0 || b_.vz[i] != 0;
  }
  [[nodiscard]] bool still() const { return still_; }
  [[nodiscard]] std::uint64_t layout_version() const { return layout_version_; }
  void set_material(std::size_t index, const Material& m);
  [[nodiscard]] bool has_surface_velocity(std::size_t i) const {
    return motion_of_[i] >= 0 && surface_[static_cast<std::size_t>(motion_of_[i])];
  }
  [[nodiscard]] std::array<Vec3, 2> momentum() const;
  using Contact = MeshSystem::Contact;
  [[nodiscard]] const std::vector<Contact>& contacts() const { return contacts_; }
  using State = MeshSystem::State;
  [[nodiscard]] State state() const { return {b_, step_, time_, stats_.dissipated, contacts_}; }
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
