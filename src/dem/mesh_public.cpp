// MeshSystem: the public face of the mesh DEM, each call handed to its MeshEngine
// (mesh_engine.hpp) — the header a user includes shows the interface, not the triangles,
// grids and scratch behind it.
#include <memory>
#include <utility>

#include "mesh_engine.hpp"

namespace cascade {

MeshSystem::MeshSystem(MeshSettings settings, std::vector<MeshShape> shapes, RigidBodies bodies)
    : e_(std::make_unique<MeshEngine>(std::move(settings), std::move(shapes), std::move(bodies))) {}
MeshSystem::MeshSystem(const MeshSystem& other) : e_(std::make_unique<MeshEngine>(*other.e_)) {}
MeshSystem& MeshSystem::operator=(const MeshSystem& other) {
  if (this != &other) e_ = std::make_unique<MeshEngine>(*other.e_);
  return *this;
}
MeshSystem::MeshSystem(MeshSystem&&) noexcept = default;
MeshSystem& MeshSystem::operator=(MeshSystem&&) noexcept = default;
MeshSystem::~MeshSystem() = default;

void MeshSystem::step() { e_->step(); }
void MeshSystem::start_step() { e_->start_step(); }
void MeshSystem::finish_step() { e_->finish_step(); }
void MeshSystem::add_force(std::size_t i, const Vec3& f, const Vec3& t) { e_->add_force(i, f, t); }

const RigidBodies& MeshSystem::bodies() const { return e_->bodies(); }
const std::vector<MeshShape>& MeshSystem::shapes() const { return e_->shapes(); }
const MeshSettings& MeshSystem::settings() const { return e_->settings(); }
std::uint64_t MeshSystem::step_count() const { return e_->step_count(); }
double MeshSystem::time() const { return e_->time(); }
double MeshSystem::critical_time_step() const { return e_->critical_time_step(); }
MeshStats MeshSystem::stats() const { return e_->stats(); }
const MeshTimings& MeshSystem::timings() const { return e_->timings(); }
Vec3 MeshSystem::world_vertex(std::size_t i, std::size_t k) const { return e_->world_vertex(i, k); }
Vec3 MeshSystem::angular_velocity(std::size_t i) const { return e_->angular_velocity(i); }
double MeshSystem::power(std::size_t i) const { return e_->power(i); }
Vec3 MeshSystem::surface_velocity(std::size_t i, const Vec3& normal) const { return e_->surface_velocity(i, normal); }

void MeshSystem::set_gravity(const Vec3& g) { e_->set_gravity(g); }
void MeshSystem::set_active(std::size_t body, bool active) { e_->set_active(body, active); }
bool MeshSystem::active(std::size_t body) const { return e_->active(body); }
void MeshSystem::set_plane_active(std::size_t wall, bool active) { e_->set_plane_active(wall, active); }
bool MeshSystem::moves(std::size_t i) const { return e_->moves(i); }
bool MeshSystem::still() const { return e_->still(); }
std::uint64_t MeshSystem::layout_version() const { return e_->layout_version(); }
void MeshSystem::set_material(std::size_t index, const Material& m) { e_->set_material(index, m); }
bool MeshSystem::has_surface_velocity(std::size_t i) const { return e_->has_surface_velocity(i); }
std::array<Vec3, 2> MeshSystem::momentum() const { return e_->momentum(); }

const std::vector<MeshSystem::Contact>& MeshSystem::contacts() const { return e_->contacts(); }
MeshSystem::State MeshSystem::state() const { return e_->state(); }
void MeshSystem::restore(State state) { e_->restore(std::move(state)); }

}  // namespace cascade
