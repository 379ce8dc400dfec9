#include "cascade/models/fire.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"

namespace cascade::models {

namespace {

Vec3 unit_vector(Random& rng) {
  const double z = rng.uniform(-1, 1), phi = 2 * std::numbers::pi * rng.uniform(), s = std::sqrt(1 - z * z);
  return {s * std::cos(phi), s * std::sin(phi), z};
}
constexpr int kModes = 8;

}  // namespace

FireSystem::FireSystem(FireSettings settings) : s_(std::move(settings)) {
  if (!(s_.dt > 0)) throw Error("[simulation] dt must be positive");
  if (!(s_.ambient_temperature > 0)) throw Error("[model] ambient_temperature must be positive");
  if (!(s_.cooling >= 0)) throw Error("[model] cooling must be >= 0");
  if (!(s_.drag_time > 0)) throw Error("[model] drag_time must be positive");
  if (!(s_.turbulence >= 0) || !(s_.turbulence_scale > 0)) throw Error("[model] turbulence must be >= 0, turbulence_scale positive");
  if (!(s_.particle_mass > 0) || !(s_.cell_size > 0)) throw Error("[model] particle_mass and cell_size must be positive");
  if (s_.emitters.empty()) throw Error("no [[emitters]]: a fire needs at least one");
  Random rng(s_.seed * 0x9E3779B97F4A7C15ull + 12345);
  for (std::size_t e = 0; e < s_.emitters.size(); ++e) {
    Emitter& em = s_.emitters[e];
    if (!(em.rate >= 0) || !(em.lifetime > 0) || !(em.temperature > 0) || !(em.velocity_spread >= 0))
      throw Error(em.label + ": rate and velocity_spread must be >= 0, lifetime and temperature positive");
    if (em.kind == EmitterKind::kDisc) {
      const double len = std::sqrt(dot(em.normal, em.normal));
      if (!(len > 0) || !(em.radius > 0)) throw Error(em.label + ": a disc needs a positive radius and a non-zero normal");
      for (double& c : em.normal) c /= len;
    }
    if (em.kind == EmitterKind::kSurface && em.triangles.empty()) throw Error(em.label + ": the surface has no triangles");
    // Cumulative triangle areas: a point is drawn uniformly over the surface.
    area_first_.push_back(area_sum_.size());
    double total = 0;
    for (const auto& t : em.triangles) {
      const Vec3 u{t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]};
      const Vec3 v{t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]};
      const Vec3 c = cross(u, v);
      total += 0.5 * std::sqrt(dot(c, c));
      area_sum_.push_back(total);
    }
    if (em.kind == EmitterKind::kSurface && !(total > 0)) throw Error(em.label + ": the surface has zero area");
    random_.emplace_back(s_.seed * 0xD1B54A32D192ED03ull + e);
    owed_.push_back(0.0);
  }
  area_first_.push_back(area_sum_.size());
  // Curl noise (Bridson et al. 2007) from a potential ψ = Σ a_m e_m sin(k_m·x + φ_m): its curl
  // Σ a_m (k_m × e_m) cos(k_m·x + φ_m) is divergence-free; e_m ⊥ k_m, and the amplitudes give
  // the asked r.m.s. speed: M (a |k|)² / 2 = u_rms².
  const double kmag = 2 * std::numbers::pi / s_.turbulence_scale;
  const double amp = s_.turbulence * std::sqrt(2.0 / kModes);
  for (int m = 0; m < kModes; ++m) {
    const Vec3 khat = unit_vector(rng);
    Vec3 e = cross(khat, unit_vector(rng));
    const double len = std::sqrt(dot(e, e));
    for (double& c : e) c /= len;
    const Vec3 a = cross(khat, e);  // unit, ⊥ k
    modes_.push_back({{kmag * khat[0], kmag * khat[1], kmag * khat[2]}, {amp * a[0], amp * a[1], amp * a[2]},
                      2 * std::numbers::pi * rng.uniform()});
  }
}

double FireSystem::critical_time_step() const {
  return s_.cooling > 0 ? std::min(s_.drag_time, 1.0 / s_.cooling) : s_.drag_time;
}

namespace {
// A field as the bodies read it (fire_bodies.hpp).
FieldView field_view(const VelocityField& f) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double));  // the nodes' components side by side
  return {{f.origin[0], f.origin[1], f.origin[2]}, f.spacing, {f.nodes[0], f.nodes[1], f.nodes[2]},
          f.u.empty() ? nullptr : f.u.front().data()};
}
}  // namespace

Vec3 VelocityField::sample(const Vec3& x) const {
  Vec3 out;
  sample_field(field_view(*this), x.data(), out.data());
  return out;
}

FireView FireSystem::air_view() const {
  FireView v{};
  v.modes = modes_.data();
  v.mode_count = s_.turbulence == 0 ? 0 : static_cast<std::uint32_t>(modes_.size());
  v.field = field_ ? &field_view_ : nullptr;
  for (int a = 0; a < 3; ++a) v.wind[a] = s_.wind[a];
  return v;
}

Vec3 FireSystem::air_velocity(const Vec3& x) const {
  FieldView field;
  FireView v = air_view();
  if (field_) field = field_view(*field_), v.field = &field;
  Vec3 u;
  fire_air_velocity(v, x.data(), u.data());
  return u;
}

FireView FireSystem::view() {
  if (field_) field_view_ = field_view(*field_);
  FireView v = air_view();
  v.n = static_cast<std::uint32_t>(p_.size());
  v.p = particle_arrays(p_);
  v.id = p_.id.data();
  v.temperature = temperature_.data(), v.age = age_.data(), v.lifetime = lifetime_.data();
  const double dt = s_.dt, g = std::sqrt(dot(s_.gravity, s_.gravity));
  v.dt = dt, v.g = g;
  for (int a = 0; a < 3; ++a) v.up[a] = g > 0 ? -s_.gravity[a] / g : 0.0;
  v.ambient = s_.ambient_temperature, v.cool = std::exp(-s_.cooling * dt), v.relax = std::exp(-dt / s_.drag_time);
  v.tau = s_.drag_time;
  for (int a = 0; a < 3; ++a) v.lo[a] = s_.domain.box.min[a], v.hi[a] = s_.domain.box.max[a];
  return v;
}

Vec3 FireSystem::sample(std::size_t e) {
  const Emitter& em = s_.emitters[e];
  Random& rng = random_[e];
  switch (em.kind) {
    case EmitterKind::kPoint: return em.position;
    case EmitterKind::kBox:
      return {rng.uniform(em.box.min[0], em.box.max[0]), rng.uniform(em.box.min[1], em.box.max[1]),
              rng.uniform(em.box.min[2], em.box.max[2])};
    case EmitterKind::kDisc: {
      // Two unit vectors spanning the disc's plane.
      const Vec3& n = em.normal;
      Vec3 t = std::abs(n[0]) < 0.9 ? cross(n, {1, 0, 0}) : cross(n, {0, 1, 0});
      const double len = std::sqrt(dot(t, t));
      for (double& c : t) c /= len;
      const Vec3 b = cross(n, t);
      const double r = em.radius * std::sqrt(rng.uniform()), phi = 2 * std::numbers::pi * rng.uniform();
      const double ct = r * std::cos(phi), cb = r * std::sin(phi);
      return {em.position[0] + ct * t[0] + cb * b[0], em.position[1] + ct * t[1] + cb * b[1],
              em.position[2] + ct * t[2] + cb * b[2]};
    }
    case EmitterKind::kSurface: {
      const double* first = area_sum_.data() + area_first_[e];
      const double* last = area_sum_.data() + area_first_[e + 1];
      const double pick = rng.uniform() * last[-1];
      const auto k = static_cast<std::size_t>(std::upper_bound(first, last, pick) - first);
      const auto& t = em.triangles[std::min(k, em.triangles.size() - 1)];
      double u = rng.uniform(), v = rng.uniform();
      if (u + v > 1) u = 1 - u, v = 1 - v;  // uniform over the triangle
      return {t[0][0] + u * (t[1][0] - t[0][0]) + v * (t[2][0] - t[0][0]),
              t[0][1] + u * (t[1][1] - t[0][1]) + v * (t[2][1] - t[0][1]),
              t[0][2] + u * (t[1][2] - t[0][2]) + v * (t[2][2] - t[0][2])};
    }
  }
  return em.position;
}

void FireSystem::emit(std::size_t e, std::size_t count, Births to) {
  const Emitter& em = s_.emitters[e];
  for (std::size_t k = 0; k < count; ++k) {
    const Vec3 x = sample(e);
    Vec3 v = em.velocity;
    if (em.velocity_spread > 0) {
      Random& rng = random_[e];
      const Vec3 dir = unit_vector(rng);
      const double r = em.velocity_spread * std::cbrt(rng.uniform());
      for (int a = 0; a < 3; ++a) v[a] += r * dir[a];
    }
    to.p.add(static_cast<std::uint32_t>(emitted_++), x, v);
    to.temperature.push_back(em.temperature);
    to.age.push_back(0.0);
    to.lifetime.push_back(em.lifetime);
  }
}

void FireSystem::emit_all(Births to) {
  // rate · dt per emitter, the fractions carried to the next step.
  for (std::size_t e = 0; e < s_.emitters.size(); ++e) {
    // The part of this step's interval [t, t + dt) before the emitter stops.
    owed_[e] += s_.emitters[e].rate * std::clamp(s_.emitters[e].stop - time_, 0.0, s_.dt);
    const auto count = static_cast<std::size_t>(std::floor(owed_[e]));
    owed_[e] -= double(count);
    emit(e, count, to);
  }
}

GridSpec FireSystem::sort_spec() const {
  GridSpec spec;
  spec.cell_size = s_.cell_size;
  return spec;
}

void FireSystem::step() {
  // The moves (fire_move), then the deaths and the births.
  const std::size_t n = p_.size();
  const FireView v = view();
  parallel_for(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) fire_move(i, v);
  }, 2048);
  if (!solids_.empty()) keep_out_of_solids();
  // Deaths (end of life, or out of the domain: smoke leaves the scene), keeping the order.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const FireFate fate = fire_fate(i, v);
    if (!fate.finite)
      throw Error("step " + std::to_string(step_ + 1) + ": fire particle " + std::to_string(p_.id[i]) + " is not finite");
    if (!fate.keep) continue;
    if (kept != i) {
      for (AlignedVector<double>* a : {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.ax, &p_.ay, &p_.az, &temperature_, &age_, &lifetime_})
        (*a)[kept] = (*a)[i];
      p_.id[kept] = p_.id[i];
    }
    ++kept;
  }
  for (AlignedVector<double>* a : {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.ax, &p_.ay, &p_.az, &temperature_, &age_, &lifetime_})
    a->resize(kept);
  p_.id.resize(kept);
  emit_all({p_, temperature_, age_, lifetime_});
  ++step_;
  time_ += s_.dt;
  // Locality for whoever walks the particles next (renderer, probes): grid order now and then.
  if (step_ % 16 == 0 && p_.size() > 0) sorter_.sort(p_, grid_, sort_spec(), {&temperature_, &age_, &lifetime_});
}

void FireSystem::set_step_backend(std::shared_ptr<FireBackend> backend) {
  if (backend && (!solids_.empty() || field_))
    throw Error("fire particles with solids or an air field (a World, the vortex model) step on the CPU only");
  backend_ = std::move(backend);
}

void FireSystem::advance(std::uint64_t steps) {
  if (!backend_) {
    for (std::uint64_t s = 0; s < steps; ++s) step();
    return;
  }
  // step()'s passes in its order: the moves and deaths on the backend, the births drawn here and
  // appended there, the sort into grid order every 16 steps there.
  if (steps == 0) return;
  if (!solids_.empty() || field_)
    throw Error("fire particles with solids or an air field (a World, the vortex model) step on the CPU only");
  FireBackend& device = *backend_;
  device.upload(view());
  // The backend's particles into the host's arrays.
  auto take_back = [&] {
    const std::size_t n = device.size();
    for (AlignedVector<double>* a : {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.ax, &p_.ay, &p_.az, &temperature_, &age_, &lifetime_})
      a->resize(n);  // (the count changes: births and deaths)
    p_.id.resize(n);
    device.download(view());
  };
  for (std::uint64_t s = 0; s < steps; ++s) {
    const std::size_t bad = device.move(view());
    if (bad < device.size()) {
      take_back();
      throw Error("step " + std::to_string(step_ + 1) + ": fire particle " + std::to_string(p_.id[bad]) + " is not finite");
    }
    for (AlignedVector<double>* a : {&born_.x, &born_.y, &born_.z, &born_.vx, &born_.vy, &born_.vz, &born_.ax, &born_.ay, &born_.az,
                                     &born_temperature_, &born_age_, &born_lifetime_})
      a->clear();  // (their memory kept for the next step's births)
    born_.id.clear();
    emit_all({born_, born_temperature_, born_age_, born_lifetime_});
    FireView born = view();
    born.n = static_cast<std::uint32_t>(born_.size());
    born.p = particle_arrays(born_), born.id = born_.id.data();
    born.temperature = born_temperature_.data(), born.age = born_age_.data(), born.lifetime = born_lifetime_.data();
    if (born.n > 0) device.append(born);
    ++step_;
    time_ += s_.dt;
    if (step_ % 16 == 0 && device.size() > 0) {
      Box box;
      device.bounds(box.min.data(), box.max.data());
      device.sort(UniformGrid::layout_for(box, sort_spec(), device.size()));
    }
  }
  take_back();
}

FireStats FireSystem::stats() const {
  FireStats st;
  st.energy = energies(p_, s_.particle_mass, s_.gravity);
  st.alive = p_.size();
  st.emitted = emitted_;
  for (double t : temperature_) st.mean_temperature += t, st.max_temperature = std::max(st.max_temperature, t);
  if (st.alive > 0) st.mean_temperature /= double(st.alive);
  return st;
}

std::size_t FireSystem::memory_bytes() const {
  return p_.memory_bytes() + grid_.memory_bytes() + sorter_.memory_bytes() +
         (temperature_.capacity() + age_.capacity() + lifetime_.capacity()) * sizeof(double);
}

FireSystem::State FireSystem::state() const {
  State st{p_, temperature_, age_, lifetime_, owed_, {}, step_, emitted_, time_};
  for (const Random& r : random_) st.random.push_back(r.state());
  return st;
}

void FireSystem::restore(State st) {
  const std::size_t n = st.particles.size();
  if (st.temperature.size() != n || st.age.size() != n || st.lifetime.size() != n || st.owed.size() != owed_.size() ||
      st.random.size() != random_.size())
    throw Error("the checkpoint does not belong to this fire scene (emitters or arrays differ)");
  st.particles.check_finite("checkpoint");
  if (!all_finite(st.temperature) || !all_finite(st.age) || !all_finite(st.lifetime) || !all_finite(st.owed) ||
      !std::isfinite(st.time) || st.time < 0)
    throw Error("checkpoint: a temperature, age, lifetime or the time is not a finite number");
  p_ = std::move(st.particles);
  temperature_ = std::move(st.temperature);
  age_ = std::move(st.age);
  lifetime_ = std::move(st.lifetime);
  owed_ = std::move(st.owed);
  for (std::size_t e = 0; e < random_.size(); ++e) random_[e] = Random(st.random[e]);
  step_ = st.step;
  emitted_ = st.emitted;
  time_ = st.time;
}

}  // namespace cascade::models
