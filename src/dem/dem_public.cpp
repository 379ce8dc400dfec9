// DemSystem: the public face of the sphere DEM, each call handed to its DemEngine
// (dem_engine.hpp) — the header a user includes shows the interface, not the arrays, lists and
// stores behind it.
#include <memory>
#include <utility>

#include "dem_engine.hpp"

namespace cascade {

DemSystem::DemSystem(DemSettings settings, Particles particles, Halo* halo)
    : e_(std::make_unique<DemEngine>(std::move(settings), std::move(particles), halo)) {}
DemSystem::DemSystem(const DemSystem& other) : e_(std::make_unique<DemEngine>(*other.e_)) {}
DemSystem& DemSystem::operator=(const DemSystem& other) {
  if (this != &other) e_ = std::make_unique<DemEngine>(*other.e_);
  return *this;
}
DemSystem::DemSystem(DemSystem&&) noexcept = default;
DemSystem& DemSystem::operator=(DemSystem&&) noexcept = default;
DemSystem::~DemSystem() = default;

// Every call but the stepping ones and a few plain facts first gives an open step its last half
// kick (advance(steps, StepEnd::kOpen)): what they read or change is then the whole step's.
DemEngine& DemSystem::closed() const {
  e_->close_step();
  return *e_;
}

void DemSystem::step() { e_->step(); }
void DemSystem::advance(std::uint64_t steps, StepEnd end) { e_->advance(steps, end == StepEnd::kOpen); }
void DemSystem::close_step() { e_->close_step(); }
bool DemSystem::step_open() const { return e_->step_open(); }
const Particles& DemSystem::open_particles() const { return e_->particles(); }
void DemSystem::start_step() { e_->start_step(); }
void DemSystem::finish_step() { e_->finish_step(); }
DemSystem::ForceArrays DemSystem::coupled_forces() { return e_->coupled_forces(); }

const Particles& DemSystem::particles() const { return closed().particles(); }
std::size_t DemSystem::owned_count() const { return e_->owned_count(); }
Halo* DemSystem::halo() const { return e_->halo(); }
const DemSettings& DemSystem::settings() const { return e_->settings(); }
std::uint64_t DemSystem::step_count() const { return e_->step_count(); }
double DemSystem::time() const { return e_->time(); }
DemStats DemSystem::stats() const { return closed().stats(); }
double DemSystem::critical_time_step() const { return e_->critical_time_step(); }
DemSystem::RestOverlap DemSystem::rest_overlap() const { return e_->rest_overlap(); }
const PairCoefficients& DemSystem::contact_coefficients(int a, int b) const { return e_->contact_coefficients(a, b); }
std::uint64_t DemSystem::rebuilds() const { return e_->rebuilds(); }
std::uint64_t DemSystem::list_version() const { return e_->list_version(); }
double DemSystem::skin() const { return e_->skin(); }
std::size_t DemSystem::memory_bytes() const { return e_->memory_bytes(); }

DemSystem::State DemSystem::state() const { return closed().state(); }
void DemSystem::restore(State state) { e_->restore(std::move(state)); }
DemSystem::LocalState DemSystem::local_state() const { return closed().local_state(); }
DemSystem::State DemSystem::owned_particles() const { return closed().owned_particles(); }
void DemSystem::restore(LocalState state) { e_->restore(std::move(state)); }

void DemSystem::add_particles(const Particles& added) { closed().add_particles(added); }
void DemSystem::remove_particles(std::span<const std::uint32_t> ids) { closed().remove_particles(ids); }
std::vector<DemSystem::ContactRecord> DemSystem::contact_records(bool walls_only) const {
  return closed().contact_records(walls_only);
}
std::vector<DemSystem::ContactRecord> DemSystem::local_contact_records() const {
  return closed().contact_records(false, DemEngine::RecordScope::kOwnRows);
}
std::vector<DemSystem::ContactRecord> DemSystem::owned_particle_contacts() const {
  return closed().contact_records(false, DemEngine::RecordScope::kOwnedParticles);
}
void DemSystem::refresh_ghosts() { closed().refresh_ghosts(); }

void DemSystem::set_gravity(const Vec3& g) { closed().set_gravity(g); }
void DemSystem::set_wall_active(std::size_t wall, bool active) { closed().set_wall_active(wall, active); }
bool DemSystem::wall_active(std::size_t wall) const { return e_->wall_active(wall); }
double DemSystem::interaction_range() const { return e_->interaction_range(); }
void DemSystem::set_material(std::size_t index, const Material& m) { closed().set_material(index, m); }
void DemSystem::set_velocities(std::span<const std::uint32_t> ids, std::span<const double> v) {
  closed().set_velocities(ids, v);
}
void DemSystem::set_positions(std::span<const std::uint32_t> ids, std::span<const double> x) {
  closed().set_positions(ids, x);
}
void DemSystem::retain_replaced_storage(bool on) { e_->retain_replaced_storage(on); }
void DemSystem::set_step_backend(std::shared_ptr<StepBackend> backend) { closed().set_step_backend(std::move(backend)); }
const StepBackend* DemSystem::step_backend() const { return e_->step_backend(); }

}  // namespace cascade
