#include "cascade/dem/particle_flow.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/halo.hpp"

namespace cascade {

namespace {

double sphere_mass(double r, const Material& m) { return m.density * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// A batch's random stream: from the seed and the step alone (resumable without state).
Random batch_random(std::uint64_t seed, std::uint64_t step) {
  Random mix(seed * 0x9E3779B97F4A7C15ull + step);
  return Random(mix.next());
}

bool finite_box(const Box& b) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(b.min[a]) || !std::isfinite(b.max[a]) || !(b.max[a] > b.min[a])) return false;
  return true;
}

}  // namespace

bool FlowRegion::contains(const Vec3& x) const {
  if (cylinder) return cylinder->contains(x);
  for (int a = 0; a < 3; ++a)
    if (!(x[a] >= box.min[a] && x[a] <= box.max[a])) return false;
  return true;
}

ParticleFlow::ParticleFlow(std::vector<InsertDef> inserts, std::vector<RemoveDef> removes,
                           std::vector<Material> materials, std::vector<Wall> walls, double dt, std::uint64_t first_id)
    : inserts_(std::move(inserts)), removes_(std::move(removes)), materials_(std::move(materials)),
      walls_(std::move(walls)), dt_(dt) {
  for (const InsertDef& d : inserts_) {
    const std::string who = d.name;
    if (d.material < 0 || d.material >= static_cast<int>(materials_.size())) throw Error(who + ": unknown material");
    if (!d.region.cylinder && !d.region.face && !finite_box(d.region.box))
      throw Error(who + ": the region must be a box with min < max");
    if (d.region.face) {
      const SweptFace& f = *d.region.face;
      if (f.triangles.empty() || !(f.area() > 0) || !std::isfinite(f.area())) throw Error(who + ": the face has no area");
      if (!(f.length >= 2.0 * d.radius.max) || !std::isfinite(f.length))
        throw Error(who + ": the layer in front of the face ('length') must hold its largest sphere (2 r_max)");
      if (!(std::abs(dot(f.direction, f.direction) - 1.0) < 1e-9)) throw Error(who + ": the direction must be a unit vector");
    }
    if (d.refill >= 0) {
      if (d.refill >= static_cast<int>(removes_.size())) throw Error(who + ": 'refill' names no outlet");
      if (d.rate != 0 || d.mass_rate != 0) throw Error(who + ": 'refill' replaces 'rate' and 'mass_rate'");
    } else if (!(d.rate >= 0) || !(d.mass_rate >= 0) || !std::isfinite(d.rate) || !std::isfinite(d.mass_rate) ||
               (d.rate > 0) == (d.mass_rate > 0)) {
      throw Error(who + ": give one of 'rate' [particles/s] or 'mass_rate' [kg/s], a positive number");
    }
    if (!std::isfinite(d.start) || d.start < 0 || !(d.stop > d.start))
      throw Error(who + ": 'stop' must come after 'start' (times >= 0)");
    if (d.every == 0) throw Error(who + ": 'every' must be at least 1 step");
    if (!(d.velocity_spread >= 0) || !std::isfinite(d.velocity_spread)) throw Error(who + ": 'velocity_spread' must be >= 0");
    // The mean particle mass of the distribution (a fixed sample: the same on every run).
    Random rng(0x5eed);
    double sum = 0;
    constexpr int kSample = 20000;
    for (int k = 0; k < kSample; ++k) sum += sphere_mass(draw_radius(d.radius, rng), materials_[static_cast<std::size_t>(d.material)]);
    mean_mass_.push_back(sum / kSample);
  }
  for (const RemoveDef& d : removes_) {
    if (d.region.face) throw Error(d.name + ": an outlet is a box or a cylinder, not a face");
    if (!d.region.cylinder && !finite_box(d.region.box)) throw Error(d.name + ": the region must be a box with min < max");
    if (d.every == 0) throw Error(d.name + ": 'every' must be at least 1 step");
  }
  state_.next_id = first_id;
  state_.inserted.assign(inserts_.size(), 0);
  state_.inserted_mass.assign(inserts_.size(), 0.0);
  state_.removed.assign(removes_.size() * materials_.size(), 0);
  state_.removed_mass.assign(removes_.size() * materials_.size(), 0.0);
}

bool ParticleFlow::due(std::uint64_t step) const {
  for (const RemoveDef& d : removes_)
    if (step % d.every == 0) return true;
  const double t = double(step) * dt_;
  for (const InsertDef& d : inserts_)
    if (step % d.every == 0 && t > d.start && t - double(d.every) * dt_ < d.stop) return true;
  return false;
}

std::uint64_t ParticleFlow::next_due(std::uint64_t step) const {
  std::uint64_t next = std::numeric_limits<std::uint64_t>::max();
  for (const RemoveDef& d : removes_) next = std::min(next, (step / d.every + 1) * d.every);
  for (const InsertDef& d : inserts_) next = std::min(next, (step / d.every + 1) * d.every);
  return next;
}

namespace {

// Doubles of every process, concatenated in process order (one process: its own).
std::vector<double> everywhere(std::vector<double> mine, Halo* halo) {
  if (!halo) return mine;
  const std::vector<char> bytes = halo->all_gather({reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(double)});
  std::vector<double> all(bytes.size() / sizeof(double));
  std::memcpy(all.data(), bytes.data(), all.size() * sizeof(double));
  return all;
}

}  // namespace

FlowChanges ParticleFlow::changes(const Particles& now, std::uint64_t step, double time,
                                  std::span<const std::uint8_t> plane_active, std::size_t owned, Halo* halo) {
  FlowChanges out;
  const std::size_t nm = materials_.size();
  const std::size_t n = std::min(owned, now.size());
  // Outlets first: what is in them leaves, counted by the first outlet that holds it. The
  // counters add up every process's, in id order: the same sums on any process count.
  std::vector<double> gone;  // (id, counter, mass) of what leaves here
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t o = 0; o < removes_.size(); ++o) {
      if (step % removes_[o].every != 0 || !removes_[o].region.contains({now.x[i], now.y[i], now.z[i]})) continue;
      out.removed.push_back(now.id[i]);
      gone.insert(gone.end(), {double(now.id[i]), double(o * nm + static_cast<std::size_t>(now.material[i])), 1.0 / now.inv_mass[i]});
      break;
    }
  if (!removes_.empty()) {
    gone = everywhere(std::move(gone), halo);
    std::vector<std::size_t> order(gone.size() / 3);
    for (std::size_t q = 0; q < order.size(); ++q) order[q] = 3 * q;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return gone[a] < gone[b]; });
    for (const std::size_t q : order) {
      const auto k = static_cast<std::size_t>(gone[q + 1]);
      ++state_.removed[k];
      state_.removed_mass[k] += gone[q + 2];
    }
    out.removed_anywhere = order.size();
  }
  // Then each insert due: as many as its rate asks for by now, where they fit. The particles
  // that could overlap a new one (near a due insert's region) come from every process; every
  // process places the same batch and keeps the new particles it owns.
  std::vector<std::uint64_t> wanted(inserts_.size(), 0);
  bool any = false;
  for (std::size_t k = 0; k < inserts_.size(); ++k) {
    const InsertDef& d = inserts_[k];
    if (step % d.every != 0 || !(time > d.start)) continue;
    const double elapsed = std::min(time, d.stop) - d.start;
    double wanted_f = 0;
    if (d.refill >= 0) {  // what the outlet has taken so far (this boundary's included), less what came back
      if (time > d.stop) continue;
      std::uint64_t taken = 0;
      for (std::size_t m = 0; m < nm; ++m) taken += state_.removed[static_cast<std::size_t>(d.refill) * nm + m];
      wanted_f = double(taken) - double(state_.inserted[k]);
    } else {
      wanted_f = d.rate > 0 ? std::floor(d.rate * elapsed) - double(state_.inserted[k])
                            : std::ceil((d.mass_rate * elapsed - state_.inserted_mass[k]) / mean_mass_[k]);
    }
    if (d.total > 0) wanted_f = std::min(wanted_f, double(d.total) - double(state_.inserted[k]));
    if (!(wanted_f >= 1)) continue;
    wanted[k] = static_cast<std::uint64_t>(std::min(wanted_f, 1e6));  // at most 10^6 per batch
    any = true;
  }
  if (!any) return out;
  std::vector<double> near;  // (x, y, z, r) of the particles here that a new one could touch
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < inserts_.size(); ++k) {
      if (wanted[k] == 0) continue;
      const FlowRegion& g = inserts_[k].region;
      const Box b = g.cylinder ? g.cylinder->bounds() : g.face ? g.face->bounds() : g.box;
      const double reach = now.radius[i] + inserts_[k].radius.max;
      bool inside = true;
      const double x[3] = {now.x[i], now.y[i], now.z[i]};
      for (int a = 0; a < 3; ++a) inside = inside && x[a] >= b.min[a] - reach && x[a] <= b.max[a] + reach;
      if (!inside) continue;
      near.insert(near.end(), {x[0], x[1], x[2], now.radius[i]});
      break;
    }
  near = everywhere(std::move(near), halo);
  std::vector<double> ex, ey, ez, er;  // (they also take the particles earlier inserts placed in this batch)
  for (std::size_t q = 0; q + 4 <= near.size(); q += 4)
    ex.push_back(near[q]), ey.push_back(near[q + 1]), ez.push_back(near[q + 2]), er.push_back(near[q + 3]);
  for (std::size_t k = 0; k < inserts_.size(); ++k) {
    if (wanted[k] == 0) continue;
    const InsertDef& d = inserts_[k];
    RandomPackingDef pack;
    pack.region = d.region.box;
    pack.cylinder = d.region.cylinder;
    pack.face = d.region.face;
    pack.count = wanted[k];
    pack.radius = d.radius;
    pack.best_effort = true;
    Random rng = batch_random(d.seed, step);
    const GeneratedSpheres g = generate_random_packing(pack, rng, {ex, ey, ez, er});
    const Material& m = materials_[static_cast<std::size_t>(d.material)];
    const double target_mass = d.mass_rate * (std::min(time, d.stop) - d.start);
    for (std::size_t q = 0; q < g.centre.size(); ++q) {
      const Vec3& x = g.centre[q];
      const double r = g.radius[q];
      bool clear = true;
      for (std::size_t k2 = 0; k2 < walls_.size(); ++k2)  // the planes that are in
        if ((plane_active.empty() || plane_active[k2]) && dot(sub(x, walls_[k2].point), walls_[k2].normal) < r)
          clear = false;
      if (!clear) continue;
      if (d.mass_rate > 0 && state_.inserted_mass[k] >= target_mass) break;
      Vec3 v = d.velocity;
      for (double& c : v) c += d.velocity_spread * (2.0 * rng.uniform() - 1.0);
      if (state_.next_id >= 0x80000000u) throw Error(d.name + ": particle ids are used up (2^31)");
      const auto id = static_cast<std::uint32_t>(state_.next_id++);
      if (!halo || halo->owns(x[0], x[1], x[2])) out.added.add(id, r, m, d.material, x, v, {0, 0, 0});
      ++out.added_anywhere;
      ex.push_back(x[0]), ey.push_back(x[1]), ez.push_back(x[2]), er.push_back(r);
      ++state_.inserted[k];
      state_.inserted_mass[k] += sphere_mass(r, m);
    }
  }
  return out;
}

void ParticleFlow::restore(FlowState st) {
  if (st.inserted.size() != inserts_.size() || st.inserted_mass.size() != inserts_.size() ||
      st.removed.size() != removes_.size() * materials_.size() || st.removed_mass.size() != st.removed.size())
    throw Error("the checkpoint's insertion and outlet counters do not fit this scene's [[insert]] and [[remove]] tables");
  for (double m : st.inserted_mass)
    if (!std::isfinite(m) || m < 0) throw Error("the checkpoint's inserted mass is not a number >= 0");
  for (double m : st.removed_mass)
    if (!std::isfinite(m) || m < 0) throw Error("the checkpoint's removed mass is not a number >= 0");
  state_ = std::move(st);
}

std::vector<std::string> ParticleFlow::columns() const {
  std::vector<std::string> c;
  for (const InsertDef& d : inserts_) c.push_back(d.name + "_inserted");
  for (const RemoveDef& d : removes_) {
    c.push_back(d.name + "_count");
    c.push_back(d.name + "_mass");
    if (materials_.size() > 1)
      for (const Material& m : materials_) c.push_back(d.name + "_mass_" + m.name);
  }
  return c;
}

void ParticleFlow::values(std::vector<double>& out) const {
  const std::size_t nm = materials_.size();
  for (std::size_t k = 0; k < inserts_.size(); ++k) out.push_back(double(state_.inserted[k]));
  for (std::size_t o = 0; o < removes_.size(); ++o) {
    double count = 0, mass = 0;
    for (std::size_t m = 0; m < nm; ++m) count += double(state_.removed[o * nm + m]), mass += state_.removed_mass[o * nm + m];
    out.push_back(count);
    out.push_back(mass);
    if (nm > 1)
      for (std::size_t m = 0; m < nm; ++m) out.push_back(state_.removed_mass[o * nm + m]);
  }
}

}  // namespace cascade
