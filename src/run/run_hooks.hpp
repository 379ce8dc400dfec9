#pragma once
// What `cascade run` does at step boundaries and adds to stats.csv besides the systems' own
// numbers: mesh walls' loads, [[events]] (staged runs), [[insert]] and [[remove]] (the flow).
// Internal to src/run.
#include <algorithm>
#include <span>
#include <string>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/dem/particle_flow.hpp"
#include "cascade/world/world.hpp"
#include "cascade/io/scene.hpp"
#include "time_loop.hpp"

namespace cascade::run_detail {

// stats.csv columns NAME_fx, NAME_fy, NAME_fz, NAME_tx, NAME_ty, NAME_tz, NAME_power of every
// mesh wall after the probes': the force the particles exert on it, its torque about its axis
// point (a turning wall) or its position, its power (docs/scene-format.md); with the energy
// ledger of a world (`world`) also NAME_work, the work its prescribed motion has done.
class WallLoads {
 public:
  WallLoads(const MeshScene& mesh, const MeshSystem& sys, std::vector<std::string> probe_columns,
            const World* world = nullptr)
      : columns_(std::move(probe_columns)), world_(world) {
    const RigidBodies& b = sys.bodies();
    for (const auto& [id, name] : mesh.wall_names) {
      for (std::size_t i = 0; i < b.size(); ++i)
        if (b.id[i] == id) slots_.push_back(i);
      for (const char* c : {"_fx", "_fy", "_fz", "_tx", "_ty", "_tz", "_power"}) columns_.push_back(name + c);
      if (world_) columns_.push_back(name + "_work");
    }
  }
  [[nodiscard]] const std::vector<std::string>& columns() const { return columns_; }
  std::span<const double> operator()(const MeshSystem& sys, std::span<const double> probes) {
    values_.assign(probes.begin(), probes.end());
    const RigidBodies& b = sys.bodies();
    for (std::size_t i : slots_) {
      values_.insert(values_.end(), {b.fx[i], b.fy[i], b.fz[i], b.tx[i], b.ty[i], b.tz[i], sys.power(i)});
      if (world_) values_.push_back(world_->wall_work(i));
    }
    return values_;
  }

 private:
  std::vector<std::string> columns_;
  const World* world_;
  std::vector<std::size_t> slots_;
  std::vector<double> values_;
};

// stats.csv columns NAME_fx ... NAME_tz of every named plane or box wall: the force the
// particles exert on it (its planes together) and their torque about its planes' mean point,
// summed from the frame's contacts.
class PlaneLoads {
 public:
  PlaneLoads(const Scene& scene) {
    for (const WallRef& w : scene.walls) {
      if (!w.named || w.planes.empty()) continue;
      Vec3 ref{0, 0, 0};
      for (std::size_t p : w.planes) ref = add(ref, scene.settings.walls[p].point);
      walls_.push_back({w.planes, mul(ref, 1.0 / double(w.planes.size()))});
      for (const char* c : {"_fx", "_fy", "_fz", "_tx", "_ty", "_tz"}) columns_.push_back(w.name + c);
    }
  }
  [[nodiscard]] bool empty() const { return walls_.empty(); }
  [[nodiscard]] const std::vector<std::string>& columns() const { return columns_; }
  /// The values, after `before`'s (an empty `contacts` gives zeros).
  void values(const std::vector<ContactRecord>& contacts, std::vector<double>& out) const {
    for (const Loaded& w : walls_) {
      Vec3 f{0, 0, 0}, t{0, 0, 0};
      for (const ContactRecord& c : contacts) {
        if (c.kind != ContactRecord::Partner::kPlane ||
            std::find(w.planes.begin(), w.planes.end(), c.partner) == w.planes.end())
          continue;
        const Vec3 on_wall = mul(add(c.normal_force, c.tangential_force), -1.0);
        f = add(f, on_wall);
        t = add(t, cross(sub(c.point, w.ref), on_wall));
      }
      out.insert(out.end(), {f[0], f[1], f[2], t[0], t[1], t[2]});
    }
  }

 private:
  struct Loaded {
    std::vector<std::size_t> planes;
    Vec3 ref;
  };
  std::vector<Loaded> walls_;
  std::vector<std::string> columns_;
};

// [[events]] at their step boundaries, after that step's frame and checkpoints (an event
// checkpoint too): a checkpoint of step S holds the state before the events of S. A run that
// resumes from S replays the events before S on the fresh system before it restores the state.
class EventRun {
 public:
  explicit EventRun(const Scene& scene) : scene_(scene) {}
  template <class System>
  void replay_before(System& sys, std::uint64_t step) {
    while (next_ < scene_.events.size() && scene_.events[next_].step < step) apply(sys, scene_.events[next_++]);
  }
  template <class System>
  Boundaries boundaries(System& sys) {
    if (scene_.events.empty()) return {};
    return {[this](std::uint64_t step) {
              for (std::size_t k = next_; k < scene_.events.size(); ++k)
                if (scene_.events[k].step > step) return scene_.events[k].step;
              return ~std::uint64_t{0};
            },
            [this, &sys](std::uint64_t step) {
              while (next_ < scene_.events.size() && scene_.events[next_].step <= step) apply(sys, scene_.events[next_++]);
            },
            {},
            [this](std::uint64_t step) {
              for (std::size_t k = next_; k < scene_.events.size() && scene_.events[k].step <= step; ++k)
                if (scene_.events[k].step == step && scene_.events[k].action == EventDef::Action::kCheckpoint) return true;
              return false;
            }};
  }

 private:
  template <class System>
  void apply(System& sys, const EventDef& e) {
    switch (e.action) {
      case EventDef::Action::kRemoveWall:
      case EventDef::Action::kAddWall: {
        const bool on = e.action == EventDef::Action::kAddWall;
        const WallRef& w = scene_.walls[e.wall];
        for (std::size_t p : w.planes) set_plane(sys, p, on);
        if (w.body_id) set_body(sys, *w.body_id, on);
        break;
      }
      case EventDef::Action::kGravity: sys.set_gravity(e.gravity); break;
      case EventDef::Action::kMaterial: sys.set_material(static_cast<std::size_t>(e.material), e.values); break;
      case EventDef::Action::kCheckpoint: break;
    }
  }
  static void set_plane(DemSystem& s, std::size_t p, bool on) { s.set_wall_active(p, on); }
  static void set_plane(World& w, std::size_t p, bool on) { w.set_plane_active(p, on); }
  static void set_plane(MeshSystem& m, std::size_t p, bool on) { m.set_plane_active(p, on); }
  static std::size_t body_index(const RigidBodies& b, std::uint32_t id) {
    for (std::size_t i = 0; i < b.size(); ++i)
      if (b.id[i] == id) return i;
    throw Error("no body with id " + std::to_string(id));
  }
  static void set_body(DemSystem&, std::uint32_t, bool) {}  // (a sphere scene has no mesh wall)
  static void set_body(World& w, std::uint32_t id, bool on) { w.set_body_active(body_index(w.bodies().bodies(), id), on); }
  static void set_body(MeshSystem& m, std::uint32_t id, bool on) { m.set_active(body_index(m.bodies(), id), on); }

  const Scene& scene_;
  std::size_t next_ = 0;
};

// [[insert]] and [[remove]] for a system with add/remove (a DemSystem or a World): the flow,
// its counters at the last good state, and the stats columns.
class FlowRun {
 public:
  FlowRun(const Scene& scene, std::uint64_t first_id)
      : flow_(scene.inserts, scene.removes, scene.settings.materials, scene.settings.walls, scene.settings.dt, first_id) {}
  [[nodiscard]] bool empty() const { return flow_.empty(); }
  template <class System, class Add, class Remove>
  Boundaries boundaries(System& sys, Add&& add, Remove&& remove) {
    if (flow_.empty()) return {};
    return {[this](std::uint64_t step) { return flow_.next_due(step); },
            [this, &sys, add, remove](std::uint64_t step) {
              if (!flow_.due(step)) return;
              const DemSystem& spheres = spheres_of(sys);
              active_.resize(spheres.settings().walls.size());
              for (std::size_t w = 0; w < active_.size(); ++w) active_[w] = spheres.wall_active(w) ? 1 : 0;
              FlowChanges c = flow_.changes(spheres.particles(), step, sys.time(), active_, spheres.owned_count(),
                                            halo_of(sys));
              if (c.removed_anywhere > 0) remove(c.removed);  // with several processes, on every one
              if (c.added_anywhere > 0) add(c.added);
            },
            [this, &sys] { kept_ = flow_.state(), kept_step_ = sys.step_count(); },
            {}};
  }
  /// The counters that go with a state of step `step`: those kept with the last good state of
  /// that step (taken before that step's insertion), else the current ones (a checkpoint is
  /// written before its step's insertion).
  [[nodiscard]] const FlowState* state_for(std::uint64_t step) const {
    return step == kept_step_ ? &kept_ : &flow_.state();
  }
  void restore(FlowState st) { flow_.restore(std::move(st)); }
  [[nodiscard]] const ParticleFlow& flow() const { return flow_; }

 private:
  static const DemSystem& spheres_of(const DemSystem& s) { return s; }
  static const DemSystem& spheres_of(const World& w) { return w.spheres(); }
  static Halo* halo_of(const DemSystem& s) { return s.halo(); }
  static Halo* halo_of(const World&) { return nullptr; }  // (one process)
  ParticleFlow flow_;
  std::vector<std::uint8_t> active_;  // the plane walls in, at a batch
  FlowState kept_;
  std::uint64_t kept_step_ = ~std::uint64_t{0};
};

// A checkpoint of another scene: without insertion or outlets the particle count is the scene's.
inline void check_count(std::size_t in_checkpoint, std::size_t in_scene, const FlowRun& flow, const std::string& path) {
  if (flow.empty() && in_checkpoint != in_scene)
    throw Error(path + ": checkpoint: it holds " + std::to_string(in_checkpoint) + " particles, the scene " +
                std::to_string(in_scene));
}

// The stats.csv columns of probes, mesh walls, plane walls and flow, in that order, and a row's values.
struct ExtraColumns {
  std::vector<std::string> names;
  std::vector<double> values;
  std::span<const double> with(std::span<const double> before, const PlaneLoads& planes,
                               const std::vector<ContactRecord>& contacts, const ParticleFlow& flow) {
    values.assign(before.begin(), before.end());
    planes.values(contacts, values);
    flow.values(values);
    return values;
  }
};

}  // namespace cascade::run_detail
