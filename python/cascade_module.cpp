// The Python module `cascade._cascade` (pybind11): a run of any scene (`World`), the engine's
// particle arrays as read-only NumPy views, and the grid's neighbour search on NumPy points.
// The Python package around it (python/cascade/) adds the scene tables as Python objects.
// docs/python.md describes the API.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "cascade/core/simd_targets.hpp"
#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/world/world.hpp"
#include "cascade/grid/neighbor_pairs.hpp"
#include "cascade/io/coarse_grain.hpp"
#include "cascade/io/contact_output.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/models/particle_set.hpp"
#include "cascade/run/simulation.hpp"

namespace py = pybind11;

namespace cascade::python {

namespace {

// A read-only 1-D view of n elements at `data`, keeping `owner` (the World) alive.
template <class T>
py::array view(const T* data, std::size_t n, const py::object& owner) {
  static const T kEmpty{};
  py::array a(py::dtype::of<T>(), {static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(sizeof(T))},
              n > 0 ? data : &kEmpty, owner);
  // Read-only without a Python call (the flag NumPy's setflags(write=False) clears).
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

template <class T>
py::array read_only_copy(const T* data, std::size_t n) {
  py::array_t<T> a(static_cast<py::ssize_t>(n));
  std::copy(data, data + n, a.mutable_data());
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// The world of a Python user: a Simulation, stepped with the GIL released.
class PyWorld {
 public:
  PyWorld(const std::string& text, const std::string& name, const std::string& base_dir, std::optional<std::string> out,
          std::optional<std::uint64_t> steps, std::optional<std::string> resume, bool quiet) {
    RunOptions o;
    if (out) o.out = *out;
    o.steps = steps;
    if (resume) o.resume = *resume;
    o.quiet = quiet;
    Scene scene = parse_scene(text, name, base_dir);
    sim_ = make_simulation(std::move(scene), o);
  }

  // Everything but the step count and the time refuses to touch the run while another Python
  // thread steps it (the steps run without the GIL): reading or changing it then would race.
  Simulation& sim() {
    check_idle();
    return *sim_;
  }
  [[nodiscard]] const Simulation& sim() const {
    check_idle();
    return *sim_;
  }
  [[nodiscard]] const Simulation& sim_while_stepping() const { return *sim_; }  // step_count, time
  void check_idle() const {
    if (stepping_) throw std::runtime_error("this world is stepping in another thread: wait until that call returns");
  }

  // Steps to `last`; Ctrl-C during the steps saves the state and raises KeyboardInterrupt.
  void run_to(std::uint64_t last) {
    check_idle();
    RunResult r;
    {
      struct Stepping {  // (reset after the GIL is back, also when the steps throw)
        bool& flag;
        explicit Stepping(bool& f) : flag(f) { flag = true; }
        ~Stepping() { flag = false; }
      } stepping(stepping_);
      sim_->leave_steps_open(kick_views == 0);
      sim_->retain_replaced_storage(views > 0);
      py::gil_scoped_release free;
      r = sim_->run_to(last);
    }
    so_far_ = r;  // (the loop's totals since the start: what finish() reports)
    so_far_.status = 0;
    if (r.status == 130) interrupted(sim_->interrupted_at());
  }
  [[noreturn]] static void interrupted(const std::string& saved) {
    PyErr_SetString(PyExc_KeyboardInterrupt, ("the state is saved in " + saved).c_str());
    throw py::error_already_set();
  }

  // Views of the spheres' arrays alive now (sphere_view_owner), and of those among them on
  // velocities, spins, forces or torques. While any lives, arrays an insertion replaces stay
  // allocated (the view reads memory, no longer updated); while none of the second kind does,
  // a call may leave its last step's second half kick open, fused into the next call's first
  // pass (what reading positions between single steps would otherwise cost).
  int views = 0, kick_views = 0;

  void step(std::uint64_t n) {
    if (n > UINT64_MAX - sim().step_count()) throw py::value_error("n is too large: the step count would overflow");
    run_to(sim_->step_count() + n);
  }

  // The sphere group (AttributeError for a scene without spheres).
  [[nodiscard]] const DemSystem& spheres() const {
    const DemSystem* s = sim().spheres();
    if (!s) throw py::attribute_error("this scene (" + std::string(sim_->kind()) + ") has no spheres");
    return *s;
  }

  [[nodiscard]] const RunResult& so_far() const { return so_far_; }

 private:
  std::unique_ptr<Simulation> sim_;
  RunResult so_far_;
  bool stepping_ = false;  // (read and written with the GIL held)
};

// The owner of a view of a sphere array: it keeps the world alive and counts itself in
// PyWorld::views (and kick_views, for a kick column) while it lives (NumPy's slices of the
// view keep it too).
py::capsule sphere_view_owner(const py::object& world, bool kick) {
  struct Owner {
    py::object world;
    bool kick;
  };
  PyWorld& w = world.cast<PyWorld&>();
  ++w.views, w.kick_views += kick ? 1 : 0;
  return py::capsule(new Owner{world, kick}, [](void* p) {
    auto* owner = static_cast<Owner*>(p);
    PyWorld& of = owner->world.cast<PyWorld&>();
    --of.views, of.kick_views -= owner->kick ? 1 : 0;
    delete owner;
  });
}

// The spheres of a world as arrays: read-only views on the engine's own storage, in storage
// order (which changes at neighbour-list rebuilds: `stamp` changes with it).
class Spheres {
 public:
  using Column = AlignedVector<double> Particles::*;
  explicit Spheres(py::object world) : world_(std::move(world)) {}
  [[nodiscard]] const DemSystem& sys() const { return world_.cast<PyWorld&>().spheres(); }
  [[nodiscard]] std::size_t size() const { return sys().owned_count(); }
  // Velocities, spins, forces and torques: what an open step's last half kick changes.
  static bool kicked(Column c) {
    for (Column k : {&Particles::vx, &Particles::vy, &Particles::vz, &Particles::wx, &Particles::wy, &Particles::wz,
                     &Particles::fx, &Particles::fy, &Particles::fz, &Particles::tx, &Particles::ty, &Particles::tz})
      if (c == k) return true;
    return false;
  }
  // The arrays as they are: the open step closed first when a kick column is read.
  [[nodiscard]] const Particles& arrays(bool kick) const { return kick ? sys().particles() : sys().open_particles(); }
  py::array column(Column member) const {
    const bool kick = kicked(member);
    return view((arrays(kick).*member).data(), size(), sphere_view_owner(world_, kick));
  }
  py::array ids() const { return view(sys().open_particles().id.data(), size(), sphere_view_owner(world_, false)); }
  py::array materials() const {
    return view(sys().open_particles().material.data(), size(), sphere_view_owner(world_, false));
  }
  [[nodiscard]] std::uint64_t stamp() const { return sys().list_version(); }
  // (n, 3) copies of three columns.
  py::array_t<double> stacked(Column a, Column b, Column c) const {
    const Particles& p = arrays(kicked(a));
    const std::size_t n = size();
    py::array_t<double> out({static_cast<py::ssize_t>(n), py::ssize_t{3}});
    auto w = out.mutable_unchecked<2>();
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<py::ssize_t>(i);
      w(k, 0) = (p.*a)[i], w(k, 1) = (p.*b)[i], w(k, 2) = (p.*c)[i];
    }
    return out;
  }
  // The storage slots of these ids now (KeyError for an id no sphere has).
  py::array_t<std::int64_t> index_of(const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& ids) const {
    const Particles& p = sys().open_particles();
    std::unordered_map<std::uint32_t, std::int64_t> slot;
    slot.reserve(size());
    for (std::size_t i = 0; i < size(); ++i) slot.emplace(p.id[i], static_cast<std::int64_t>(i));
    py::array_t<std::int64_t> out(ids.size());
    auto w = out.mutable_unchecked<1>();
    for (py::ssize_t k = 0; k < ids.size(); ++k) {
      const std::int64_t id = ids.data()[k];
      const auto it = id >= 0 && id <= std::int64_t{UINT32_MAX} ? slot.find(static_cast<std::uint32_t>(id)) : slot.end();
      if (it == slot.end()) throw py::key_error("no sphere has id " + std::to_string(id));
      w(k) = it->second;
    }
    return out;
  }

 private:
  py::object world_;
};

// Mesh bodies (or mesh walls) as arrays, the same way.
class Bodies {
 public:
  explicit Bodies(py::object world) : world_(std::move(world)) {}
  [[nodiscard]] const RigidBodies& bodies() const {
    const MeshSystem* m = world_.cast<PyWorld&>().sim().bodies();
    if (!m) throw py::attribute_error("this scene has no mesh bodies");
    return m->bodies();
  }
  py::array column(const AlignedVector<double> RigidBodies::*member) const {
    const RigidBodies& b = bodies();
    return view((b.*member).data(), b.size(), world_);
  }
  py::array ids() const { return view(bodies().id.data(), bodies().size(), world_); }

 private:
  py::object world_;
};

// A particle model's particles (SPH, spring-mass, fire, vortons): read-only copies, for the
// models re-sort their arrays by swapping buffers and fire's grow as it emits — a view would
// soon show another array, or freed memory.
class ModelParticles {
 public:
  explicit ModelParticles(py::object world) : world_(std::move(world)) {}
  [[nodiscard]] const models::ParticleSet& set() const {
    const models::ParticleSet* p = world_.cast<PyWorld&>().sim().model_particles();
    if (!p) throw py::attribute_error("this scene has no model particles");
    return *p;
  }
  py::array column(const AlignedVector<double> models::ParticleSet::*member) const {
    return read_only_copy((set().*member).data(), set().size());
  }
  py::array ids() const { return read_only_copy(set().id.data(), set().size()); }

 private:
  py::object world_;
};

// Every contact of the spheres now: particle pairs, plane walls and, in a world, mesh bodies.
std::vector<DemSystem::ContactRecord> contact_records(PyWorld& w) {
  std::vector<DemSystem::ContactRecord> records = w.spheres().contact_records();
  if (const World* world = w.sim().world())
    for (const DemSystem::ContactRecord& c : body_contact_records(world->coupling().contacts(), world->bodies().bodies()))
      records.push_back(c);
  return records;
}

// The contacts as arrays.
py::dict contacts(PyWorld& w) {
  const std::vector<DemSystem::ContactRecord> records = contact_records(w);
  const auto n = static_cast<py::ssize_t>(records.size());
  py::array_t<std::uint32_t> id(n), partner(n);
  py::array_t<std::uint8_t> kind(n);
  py::array_t<double> overlap(n);
  py::array_t<double> point({n, py::ssize_t{3}}), normal({n, py::ssize_t{3}}), fn({n, py::ssize_t{3}}),
      ft({n, py::ssize_t{3}});
  auto pw = point.mutable_unchecked<2>(), nw = normal.mutable_unchecked<2>(), fnw = fn.mutable_unchecked<2>(),
       ftw = ft.mutable_unchecked<2>();
  for (py::ssize_t k = 0; k < n; ++k) {
    const DemSystem::ContactRecord& c = records[static_cast<std::size_t>(k)];
    id.mutable_at(k) = c.id, partner.mutable_at(k) = c.partner, kind.mutable_at(k) = static_cast<std::uint8_t>(c.kind);
    overlap.mutable_at(k) = c.overlap;
    for (py::ssize_t d = 0; d < 3; ++d) {
      const auto u = static_cast<std::size_t>(d);
      pw(k, d) = c.point[u], nw(k, d) = c.normal[u], fnw(k, d) = c.normal_force[u], ftw(k, d) = c.tangential_force[u];
    }
  }
  py::dict out;
  out["id"] = id, out["partner"] = partner, out["kind"] = kind, out["point"] = point, out["normal"] = normal;
  out["normal_force"] = fn, out["tangential_force"] = ft, out["overlap"] = overlap;
  return out;
}

// The coarse-grained fields of the spheres now (io/coarse_grain.hpp) on a grid over `box`
// (default: the domain) as arrays indexed [z, y, x].
py::dict fields(PyWorld& w, double cell, double width, std::optional<std::array<double, 6>> box) {
  if (!std::isfinite(cell) || !(cell > 0)) throw py::value_error("cell must be a positive length [m]");
  if (!std::isfinite(width) || width < 0) throw py::value_error("width must be a finite length >= 0 [m] (0: the cell)");
  Box region = w.sim().scene().settings.domain;
  if (box) {
    region = Box{{(*box)[0], (*box)[1], (*box)[2]}, {(*box)[3], (*box)[4], (*box)[5]}};
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(region.min[a]) || !std::isfinite(region.max[a]) || !(region.max[a] > region.min[a]))
        throw py::value_error("box must be (xmin, ymin, zmin, xmax, ymax, zmax) with max > min");
  }
  const DemSystem::State state = w.spheres().state();
  const CoarseGrainedFields f = coarse_grain(state, contact_records(w), region, CoarseGrainSettings{cell, width},
                                             PeriodicAxes::of(w.sim().scene().settings));
  const auto nz = static_cast<py::ssize_t>(f.dims[2]), ny = static_cast<py::ssize_t>(f.dims[1]),
             nx = static_cast<py::ssize_t>(f.dims[0]);
  auto array = [&](const std::vector<double>& v, std::vector<py::ssize_t> shape) {
    py::array_t<double> a(shape);
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
  };
  py::dict out;
  out["density"] = array(f.density, {nz, ny, nx});
  out["velocity"] = array(f.velocity, {nz, ny, nx, 3});
  out["kinetic_stress"] = array(f.kinetic_stress, {nz, ny, nx, 3, 3});
  out["contact_stress"] = array(f.contact_stress, {nz, ny, nx, 3, 3});
  out["origin"] = py::make_tuple(f.origin[0], f.origin[1], f.origin[2]);
  out["spacing"] = f.spacing;
  return out;
}

using Points = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Ids = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// The ids of a setter's rows (KeyError for one no sphere can have), with an (n, 3) array of values.
std::vector<std::uint32_t> checked_ids(const Ids& ids, const Points& values, const char* what) {
  if (ids.ndim() != 1) throw py::value_error("ids must be a 1-D array");
  if (values.ndim() != 2 || values.shape(1) != 3 || values.shape(0) != ids.shape(0))
    throw py::value_error(std::string(what) + " must be an (n, 3) array, one row per id");
  std::vector<std::uint32_t> id(static_cast<std::size_t>(ids.size()));
  for (std::size_t k = 0; k < id.size(); ++k) {
    const std::int64_t i = ids.data()[k];
    if (i < 0 || i > std::int64_t{UINT32_MAX}) throw py::key_error("no sphere has id " + std::to_string(i));
    id[k] = static_cast<std::uint32_t>(i);
  }
  return id;
}

// Every pair (i, j), i < j, within the distance, sorted: exactly `cascade neighbors`'s pairs.
// One search's grid and buffers are kept for the next (a repeated search allocates only its
// result); the lock keeps two Python threads from sharing them at once.
py::array_t<std::int64_t> neighbors(const Points& points, std::optional<double> radius, std::optional<Points> radii,
                                    double margin, std::optional<double> periodic, const std::string& method,
                                    bool sorted) {
  static std::mutex lock;
  static NeighborSearch search;
  static std::vector<double> x, y, z, r;
  if (points.ndim() != 2 || points.shape(1) != 3) throw py::value_error("points must be an (n, 3) array");
  const auto n = static_cast<std::size_t>(points.shape(0));
  if (n > std::size_t{UINT32_MAX}) throw py::value_error("at most 2^32 - 1 points");
  NeighborQuery q;
  q.margin = margin;
  q.periodic_length = periodic;
  q.sorted = sorted;
  if (method != "uniform" && method != "multilevel")
    throw py::value_error("method must be \"uniform\" or \"multilevel\", got \"" + method + "\"");
  q.method = method == "multilevel" ? BroadPhase::kMultilevel : BroadPhase::kUniform;
  if (radii) {
    if (radius) throw py::value_error("give radius or radii, not both");
    if (radii->ndim() != 1 || static_cast<std::size_t>(radii->shape(0)) != n)
      throw py::value_error("radii must be a 1-D array with one radius per point");
  } else {
    if (!radius) throw py::value_error("give the search distance: radius=R, or radii=one per point");
    q.radius = *radius;
  }
  py::gil_scoped_release free;
  std::lock_guard<std::mutex> one_at_a_time(lock);
  x.resize(n), y.resize(n), z.resize(n), r.resize(radii ? n : 0);
  // The points as the grid reads them (one array per axis), in parallel; the first bad point
  // or radius is reported, whatever the thread count.
  const double* p = points.data();
  const double* given_r = radii ? radii->data() : nullptr;
  std::vector<std::size_t> bad_point(static_cast<std::size_t>(thread_count()), n), bad_radius(bad_point);
  parallel_for(n, [&](std::size_t b, std::size_t e, int w) {
    std::size_t& point = bad_point[static_cast<std::size_t>(w)];
    std::size_t& radius_at = bad_radius[static_cast<std::size_t>(w)];
    for (std::size_t i = b; i < e; ++i) {
      x[i] = p[3 * i], y[i] = p[3 * i + 1], z[i] = p[3 * i + 2];
      if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(z[i])) point = std::min(point, i);
      if (given_r) {
        r[i] = given_r[i];
        if (!std::isfinite(r[i]) || r[i] < 0) radius_at = std::min(radius_at, i);
      }
    }
  }, 16384);
  const std::size_t first_point = *std::min_element(bad_point.begin(), bad_point.end());
  const std::size_t first_radius = *std::min_element(bad_radius.begin(), bad_radius.end());
  if (first_point < n && first_point <= first_radius)
    throw Error("neighbors: point " + std::to_string(first_point) + " is not three finite numbers");
  if (first_radius < n)
    throw Error("neighbors: the radius of point " + std::to_string(first_radius) + " is not a finite number >= 0");
  const std::size_t m = search.find(x, y, z, r, q);
  py::gil_scoped_acquire held;
  py::array_t<std::int64_t> out({static_cast<py::ssize_t>(m), py::ssize_t{2}});
  std::int64_t* w = out.mutable_data();
  {
    py::gil_scoped_release writing;
    search.write({w, 2 * m});  // the pairs straight into the array, in parallel
  }
  return out;
}

}  // namespace

}  // namespace cascade::python

PYBIND11_MODULE(_cascade, m) {
  using namespace cascade;
  using namespace cascade::python;
  m.doc() = "Cascade's engine: runs of any scene, particle arrays as NumPy views, the grid's neighbour search.";
  m.attr("__version__") = CASCADE_VERSION;  // the project's, as `cascade --version` prints it
  // The SIMD target, chosen at import (a CASCADE_SIMD the CPU cannot honour fails the import, named).
  m.attr("simd_target") = simd::target_name(simd::active_target());
  // Errors meant for the user (bad input, a run that blew up): the same messages as the command line.
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  error.attr("__module__") = "cascade";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      error(e.what());
    }
  });

  m.def("set_threads", [](int n) {
    if (n < 1) throw py::value_error("threads must be at least 1");
    set_thread_count(n);
  }, py::arg("n"), "Worker threads for every following step (results do not depend on it).");
  m.def("threads", [] { return thread_count(); }, "Worker threads the steps use.");
  m.def("_recorded_scene", [](const std::string& folder) -> py::object {
    const std::optional<SceneRecord> r = read_scene_record(folder);
    if (!r) return py::none();
    return py::make_tuple(r->path, py::bytes(r->text), r->base_dir);
  });
  m.def("neighbors", &neighbors, py::arg("points"), py::kw_only(), py::arg("radius") = py::none(),
        py::arg("radii") = py::none(), py::arg("margin") = 0.0, py::arg("periodic") = py::none(),
        py::arg("method") = "uniform", py::arg("sorted") = true,
        "Every pair (i, j), i < j, of points within radius + margin (or r_i + r_j + margin with radii), sorted, "
        "as an (m, 2) int64 array: the pairs of `cascade neighbors`. periodic=L: the cube [0, L)^3 with "
        "minimum-image distances. method: \"uniform\" or \"multilevel\". sorted=False: the same pairs in "
        "the grid's order (fixed by the points), faster.");

  py::class_<PyWorld>(m, "_World")
      .def(py::init<const std::string&, const std::string&, const std::string&, std::optional<std::string>,
                    std::optional<std::uint64_t>, std::optional<std::string>, bool>(),
           py::arg("text"), py::arg("name"), py::arg("base_dir"), py::arg("out"), py::arg("steps"), py::arg("resume"),
           py::arg("quiet"))
      .def("step", &PyWorld::step, py::arg("n") = 1,
           "Advances n steps (frames, stats.csv rows, checkpoints, events and the flow on the way, as `cascade run`).")
      .def("_checkpoint", [](PyWorld& w) { return w.sim().checkpoint(); },
           "Writes a checkpoint of the current state into the output folder; returns its path.")
      .def("finish", [](PyWorld& w) { w.sim().finish(w.so_far()); },
           "Ends the run as `cascade run` does: the final checkpoint and the summary lines on stdout.")
      .def_property_readonly("_in_steps", [](const PyWorld& w) { return w.so_far().in_steps; },
                             "seconds spent in the steps themselves so far (the command line's \"time in the steps\")")
      .def_property_readonly("kind", [](const PyWorld& w) { return std::string(w.sim().kind()); })
      .def_property_readonly("step_count", [](const PyWorld& w) { return w.sim_while_stepping().step_count(); },
                             "steps done (may be read while another thread steps)")
      .def_property_readonly("time", [](const PyWorld& w) { return w.sim_while_stepping().time(); },
                             "simulated time [s] (may be read while another thread steps)")
      .def_property_readonly("dt", [](const PyWorld& w) { return w.sim().dt(); }, "time step [s]")
      .def_property_readonly("steps", [](const PyWorld& w) { return w.sim().scene().steps; }, "the scene's run length")
      .def_property_readonly("output_dir", [](const PyWorld& w) { return w.sim().scene().output.dir; })
      .def_property(
          "gravity", [](const PyWorld& w) { const Vec3 g = w.sim().gravity(); return py::make_tuple(g[0], g[1], g[2]); },
          [](PyWorld& w, const std::array<double, 3>& g) {
            if (!std::isfinite(g[0]) || !std::isfinite(g[1]) || !std::isfinite(g[2]))
              throw py::value_error("gravity must be three finite numbers [m/s^2]");
            w.sim().set_gravity({g[0], g[1], g[2]});
          },
          "gravity [m/s^2]; setting it applies from the next step (as an [[events]] gravity change)")
      .def("_set_velocities", [](PyWorld& w, const Ids& ids, const Points& v) {
        const std::vector<std::uint32_t> id = checked_ids(ids, v, "velocities");
        w.sim().set_velocities(id, {v.data(), static_cast<std::size_t>(v.size())});
      })
      .def("_set_positions", [](PyWorld& w, const Ids& ids, const Points& x) {
        const std::vector<std::uint32_t> id = checked_ids(ids, x, "positions");
        w.sim().set_positions(id, {x.data(), static_cast<std::size_t>(x.size())});
      })
      .def("_contacts", &contacts)
      .def("_fields", &fields);

  py::class_<Spheres>(m, "Spheres", "The spheres as read-only arrays in storage order (see stamp and index_of).")
      .def(py::init<py::object>())
      .def("__len__", &Spheres::size)
      .def("__repr__", [](const Spheres& s) { return "<cascade.Spheres: " + std::to_string(s.size()) + " spheres, stamp " + std::to_string(s.stamp()) + ">"; })
      .def_property_readonly("x", [](const Spheres& s) { return s.column(&Particles::x); })
      .def_property_readonly("y", [](const Spheres& s) { return s.column(&Particles::y); })
      .def_property_readonly("z", [](const Spheres& s) { return s.column(&Particles::z); })
      .def_property_readonly("vx", [](const Spheres& s) { return s.column(&Particles::vx); })
      .def_property_readonly("vy", [](const Spheres& s) { return s.column(&Particles::vy); })
      .def_property_readonly("vz", [](const Spheres& s) { return s.column(&Particles::vz); })
      .def_property_readonly("wx", [](const Spheres& s) { return s.column(&Particles::wx); })
      .def_property_readonly("wy", [](const Spheres& s) { return s.column(&Particles::wy); })
      .def_property_readonly("wz", [](const Spheres& s) { return s.column(&Particles::wz); })
      .def_property_readonly("fx", [](const Spheres& s) { return s.column(&Particles::fx); })
      .def_property_readonly("fy", [](const Spheres& s) { return s.column(&Particles::fy); })
      .def_property_readonly("fz", [](const Spheres& s) { return s.column(&Particles::fz); })
      .def_property_readonly("tx", [](const Spheres& s) { return s.column(&Particles::tx); })
      .def_property_readonly("ty", [](const Spheres& s) { return s.column(&Particles::ty); })
      .def_property_readonly("tz", [](const Spheres& s) { return s.column(&Particles::tz); })
      .def_property_readonly("radius", [](const Spheres& s) { return s.column(&Particles::radius); })
      .def_property_readonly("inv_mass", [](const Spheres& s) { return s.column(&Particles::inv_mass); })
      .def_property_readonly("ids", &Spheres::ids)
      .def_property_readonly("material", &Spheres::materials)
      .def_property_readonly("stamp", &Spheres::stamp)
      .def_property_readonly("positions", [](const Spheres& s) { return s.stacked(&Particles::x, &Particles::y, &Particles::z); })
      .def_property_readonly("velocities", [](const Spheres& s) { return s.stacked(&Particles::vx, &Particles::vy, &Particles::vz); })
      .def_property_readonly("spins", [](const Spheres& s) { return s.stacked(&Particles::wx, &Particles::wy, &Particles::wz); })
      .def_property_readonly("forces", [](const Spheres& s) { return s.stacked(&Particles::fx, &Particles::fy, &Particles::fz); })
      .def("index_of", &Spheres::index_of, py::arg("ids"));

  py::class_<Bodies>(m, "Bodies", "Mesh bodies and mesh walls as read-only arrays.")
      .def(py::init<py::object>())
      .def("__len__", [](const Bodies& b) { return b.bodies().size(); })
      .def_property_readonly("x", [](const Bodies& b) { return b.column(&RigidBodies::x); })
      .def_property_readonly("y", [](const Bodies& b) { return b.column(&RigidBodies::y); })
      .def_property_readonly("z", [](const Bodies& b) { return b.column(&RigidBodies::z); })
      .def_property_readonly("vx", [](const Bodies& b) { return b.column(&RigidBodies::vx); })
      .def_property_readonly("vy", [](const Bodies& b) { return b.column(&RigidBodies::vy); })
      .def_property_readonly("vz", [](const Bodies& b) { return b.column(&RigidBodies::vz); })
      .def_property_readonly("qw", [](const Bodies& b) { return b.column(&RigidBodies::qw); })
      .def_property_readonly("qx", [](const Bodies& b) { return b.column(&RigidBodies::qx); })
      .def_property_readonly("qy", [](const Bodies& b) { return b.column(&RigidBodies::qy); })
      .def_property_readonly("qz", [](const Bodies& b) { return b.column(&RigidBodies::qz); })
      .def_property_readonly("fx", [](const Bodies& b) { return b.column(&RigidBodies::fx); })
      .def_property_readonly("fy", [](const Bodies& b) { return b.column(&RigidBodies::fy); })
      .def_property_readonly("fz", [](const Bodies& b) { return b.column(&RigidBodies::fz); })
      .def_property_readonly("mass", [](const Bodies& b) { return b.column(&RigidBodies::mass); })
      .def_property_readonly("ids", &Bodies::ids);

  py::class_<ModelParticles>(m, "ModelParticles", "A particle model's particles (SPH, spring-mass, fire, vortons): read-only copies.")
      .def(py::init<py::object>())
      .def("__len__", [](const ModelParticles& p) { return p.set().size(); })
      .def_property_readonly("x", [](const ModelParticles& p) { return p.column(&models::ParticleSet::x); })
      .def_property_readonly("y", [](const ModelParticles& p) { return p.column(&models::ParticleSet::y); })
      .def_property_readonly("z", [](const ModelParticles& p) { return p.column(&models::ParticleSet::z); })
      .def_property_readonly("vx", [](const ModelParticles& p) { return p.column(&models::ParticleSet::vx); })
      .def_property_readonly("vy", [](const ModelParticles& p) { return p.column(&models::ParticleSet::vy); })
      .def_property_readonly("vz", [](const ModelParticles& p) { return p.column(&models::ParticleSet::vz); })
      .def_property_readonly("ids", &ModelParticles::ids);
}
