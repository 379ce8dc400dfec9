// Checkpoints of sphere, mesh and world scenes (one file), and parallel checkpoints (an index
// and a piece per process); the formats are in docs/output.md.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/io/dem_output.hpp"
#include "output_files.hpp"

namespace cascade {

using namespace io_detail;

// ---------------------------------------------------------------------------------------------
// Checkpoints: "CASCADE-CKPT" (spheres) or "CASCADE-MESH" (bodies) in the container of
// output_files.hpp.

namespace {

constexpr char kMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'C', 'K', 'P', 'T'};
// Sphere checkpoints: version 2 keeps the forces without gravity (Particles); version 1 (with
// it) is read and converted; version 3 adds the counters of insertion and outlets; version 4
// the energy ledger's dissipated energy (after the spheres' arrays).
constexpr std::uint32_t kSphereVersion = 4;
constexpr char kMeshMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'M', 'E', 'S', 'H'};
// Mesh checkpoints: version 2 adds the contacts' springs and the energy ledger after the bodies.
constexpr std::uint32_t kMeshVersion = 2;
// A World (spheres and mesh bodies): named sections "spheres", "bodies", "sphere-body", from
// version 2 "flow", from version 3 "energy" (and the spheres' section as sphere version 4), from
// version 4 which fluid follows and whether fire and vortons do, then the sections "fluid", "fire"
// and "vortex" (their states) and the spheres as they saw them (the solids).
constexpr std::uint32_t kWorldVersion = 4;
constexpr char kWorldMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'W', 'R', 'L', 'D'};

/// Every array of the bodies, in checkpoint order (B: RigidBodies or const RigidBodies).
template <class B, class F>
void for_each_body_array(B& b, F&& f) {
  for (auto* a : {&b.x, &b.y, &b.z, &b.vx, &b.vy, &b.vz, &b.qw, &b.qx, &b.qy, &b.qz, &b.lx, &b.ly, &b.lz, &b.fx,
                  &b.fy, &b.fz, &b.tx, &b.ty, &b.tz, &b.mass, &b.inv_mass, &b.i1, &b.i2, &b.i3})
    f(*a);
  f(b.id);
  f(b.shape);
  f(b.material);
}

}  // namespace

namespace {

// The sections of a checkpoint, shared by the sphere, mesh and world checkpoints.
void put_spheres(Writer& w, const DemSystem::State& st, const DemSettings& s) {
  w.value<std::uint64_t>(st.particles.size());
  w.value<std::uint64_t>(s.materials.size());
  w.value<std::uint64_t>(s.walls.size());
  w.value(st.step);
  w.value(st.rebuilds);
  w.value(st.time);
  const Particles& p = st.particles;
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx,
                        &p.ty, &p.tz, &p.radius, &p.inv_mass, &p.inv_inertia})
    w.array(*a);
  w.array(p.id);
  w.array(p.material);
  w.array(st.nbr_begin);
  w.array(st.nbr);
  w.array(st.xi);
  w.array(st.wall_begin);
  w.array(st.wall);
  w.array(st.wall_xi);
  w.array(st.x0);
  w.array(st.y0);
  w.array(st.z0);
  w.value(st.dissipated);
}

DemSystem::State get_spheres(Reader& r, std::uint32_t version, const DemSettings& s, const std::string& path) {
  const auto n = r.value<std::uint64_t>(), nm = r.value<std::uint64_t>(), nw = r.value<std::uint64_t>();
  if (nm != s.materials.size() || nw != s.walls.size())
    throw Error(path + ": the checkpoint was written for a scene with " + std::to_string(nm) + " materials and " +
                std::to_string(nw) + " walls, this scene has " + std::to_string(s.materials.size()) + " and " +
                std::to_string(s.walls.size()));
  DemSystem::State st;
  st.step = r.value<std::uint64_t>();
  st.rebuilds = r.value<std::uint64_t>();
  st.time = r.value<double>();
  Particles& p = st.particles;
  for (auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty,
                  &p.tz, &p.radius, &p.inv_mass, &p.inv_inertia})
    r.array(*a, n);
  r.array(p.id, n);
  r.array(p.material, n);
  r.array(st.nbr_begin, n + 1);
  r.array(st.nbr);
  r.array(st.xi);
  r.array(st.wall_begin, n + 1);
  r.array(st.wall);
  r.array(st.wall_xi);
  r.array(st.x0, n);
  r.array(st.y0, n);
  r.array(st.z0, n);
  if (version >= 4) st.dissipated = r.value<double>();
  st.gravity = s.gravity;
  if (version == 1)  // forces with gravity: without it, as this Cascade keeps them
    for (std::size_t i = 0; i < n; ++i) {
      const double m = 1.0 / p.inv_mass[i];
      p.fx[i] -= m * s.gravity[0], p.fy[i] -= m * s.gravity[1], p.fz[i] -= m * s.gravity[2];
    }
  return st;
}

// Insertion and outlet counters (the same layout in sphere and world checkpoints).
void put_flow(Writer& w, const FlowState* flow) {
  const FlowState none;
  const FlowState& f = flow ? *flow : none;
  w.value(f.next_id);
  w.array(f.inserted);
  w.array(f.inserted_mass);
  w.array(f.removed);
  w.array(f.removed_mass);
}

FlowState get_flow(Reader& r) {
  FlowState f;
  f.next_id = r.value<std::uint64_t>();
  r.array(f.inserted);
  r.array(f.inserted_mass);
  r.array(f.removed);
  r.array(f.removed_mass);
  return f;
}

// The bodies' arrays, then (mesh version 2, world version 3) their contacts with the springs.
void put_bodies(Writer& w, const MeshSystem::State& st, const MeshSystem& sys) {
  w.value<std::uint64_t>(st.bodies.size());
  w.value<std::uint64_t>(sys.shapes().size());
  w.value<std::uint64_t>(sys.settings().materials.size());
  w.value<std::uint64_t>(sys.settings().walls.size());
  w.value(st.step);
  w.value(st.time);
  for_each_body_array(st.bodies, [&](const auto& a) { w.array(a); });
  w.value<std::uint64_t>(st.contacts.size());
  for (const MeshSystem::Contact& c : st.contacts) {
    w.value(c.a), w.value(c.b);
    for (double v : {c.point[0], c.point[1], c.point[2], c.normal[0], c.normal[1], c.normal[2], c.depth, c.spring[0],
                     c.spring[1], c.spring[2]})
      w.value(v);
  }
}

MeshSystem::State get_bodies(Reader& r, const MeshSystem& sys, const std::string& path, bool with_contacts) {
  const auto n = r.value<std::uint64_t>(), ns = r.value<std::uint64_t>(), nm = r.value<std::uint64_t>(),
             nw = r.value<std::uint64_t>();
  if (n != sys.bodies().size() || ns != sys.shapes().size() || nm != sys.settings().materials.size() ||
      nw != sys.settings().walls.size())
    throw Error(path + ": the checkpoint was written for a scene with " + std::to_string(n) + " bodies, " +
                std::to_string(ns) + " shapes, " + std::to_string(nm) + " materials and " + std::to_string(nw) +
                " plane walls; this scene differs");
  MeshSystem::State st;
  st.step = r.value<std::uint64_t>();
  st.time = r.value<double>();
  for_each_body_array(st.bodies, [&](auto& a) { r.array(a, n); });
  if (!with_contacts) return st;  // an older file: the springs start at zero
  const auto count = r.value<std::uint64_t>();
  constexpr std::uint64_t kContactBytes = 2 * 4 + 10 * 8;
  if (count > r.left() / kContactBytes) throw Error(path + ": truncated checkpoint (the bodies' contacts)");
  st.contacts.resize(count);
  for (MeshSystem::Contact& c : st.contacts) {
    c.a = r.value<std::uint32_t>(), c.b = r.value<std::uint32_t>();
    for (double* v : {&c.point[0], &c.point[1], &c.point[2], &c.normal[0], &c.normal[1], &c.normal[2], &c.depth,
                      &c.spring[0], &c.spring[1], &c.spring[2]})
      *v = r.value<double>();
  }
  return st;
}

// A named section of a world checkpoint: its name, then its contents.
using SectionName = char[12];
void put_section(Writer& w, const SectionName& name) { w.raw(name, sizeof name); }
void expect_section(Reader& r, const SectionName& name, const std::string& path) {
  char got[12];
  r.raw(got, sizeof got);
  if (std::memcmp(got, name, sizeof got) != 0)
    throw Error(path + ": damaged checkpoint (section '" + std::string(name, sizeof name) + "' expected)");
}
constexpr SectionName kSpheresSection = {'s', 'p', 'h', 'e', 'r', 'e', 's', 0, 0, 0, 0, 0};
constexpr SectionName kBodiesSection = {'b', 'o', 'd', 'i', 'e', 's', 0, 0, 0, 0, 0, 0};
constexpr SectionName kContactsSection = {'s', 'p', 'h', 'e', 'r', 'e', '-', 'b', 'o', 'd', 'y', 0};
constexpr SectionName kFlowSection = {'f', 'l', 'o', 'w', 0, 0, 0, 0, 0, 0, 0, 0};
constexpr SectionName kEnergySection = {'e', 'n', 'e', 'r', 'g', 'y', 0, 0, 0, 0, 0, 0};
constexpr SectionName kFluidSection = {'f', 'l', 'u', 'i', 'd', 0, 0, 0, 0, 0, 0, 0};
constexpr SectionName kFireSection = {'f', 'i', 'r', 'e', 0, 0, 0, 0, 0, 0, 0, 0};
constexpr SectionName kVortexSection = {'v', 'o', 'r', 't', 'e', 'x', 0, 0, 0, 0, 0, 0};
constexpr std::size_t kSolidDoubles = 13;  // centre, velocity, spin, acceleration, radius
// Which fluid a world's checkpoint holds: 0 none, 1 SPH, 2 spring-mass.
std::uint8_t fluid_kind(const World& world) { return world.fluid() ? 1 : world.spring_mass() ? 2 : 0; }
constexpr const char* kFluidKinds[] = {"no fluid", "an SPH fluid", "spring-mass particles", "an unknown fluid"};

}  // namespace

std::string write_checkpoint(const std::string& dir, const DemSystem::State& st, const DemSettings& s,
                             const FlowState* flow) {
  return write_checkpoint_file(dir, st.step, kMagic, [&](Writer& w) {
    put_spheres(w, st, s);
    put_flow(w, flow);
  }, kSphereVersion);
}

// ---------------------------------------------------------------------------------------------
// Parallel checkpoints: an index ("CASCADE-CIDX": the step, the counters, each piece's count
// and bounds) and a piece per process ("CASCADE-CPCE": its particles as records).

namespace {

constexpr char kIndexMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'C', 'I', 'D', 'X'};
constexpr char kPieceMagic[12] = {'C', 'A', 'S', 'C', 'A', 'D', 'E', '-', 'C', 'P', 'C', 'E'};
constexpr std::uint32_t kPiecesVersion = 1;
// The index: version 2 adds each piece's part of the energy ledger.
constexpr std::uint32_t kIndexVersion = 2;
constexpr std::uint64_t kMaxPieces = 1u << 20;

std::string piece_path(const std::string& index_path, std::uint64_t piece) {
  return index_path + ".p" + std::to_string(piece);
}

}  // namespace

std::string checkpoint_path(const std::string& dir, std::uint64_t step) { return checkpoint_file_name(dir, step); }

CheckpointPiece write_checkpoint_piece(const std::string& index_path, int piece, const DemSystem::LocalState& st) {
  using L = DemSystem::LocalState;
  CheckpointPiece out;
  out.count = st.count;
  out.dissipated = st.dissipated;
  out.bounds = {{1, 1, 1}, {0, 0, 0}};
  for (std::size_t q = 0, k = 0; k < st.count; ++k, q += L::record_length(st.records, q))
    for (int a = 0; a < 3; ++a) {
      const double v = st.records[q + static_cast<std::size_t>(a)];
      out.bounds.min[a] = k == 0 ? v : std::min(out.bounds.min[a], v);
      out.bounds.max[a] = k == 0 ? v : std::max(out.bounds.max[a], v);
    }
  write_container(piece_path(index_path, static_cast<std::uint64_t>(piece)), kPieceMagic, [&](Writer& w) {
    w.value(st.step);
    w.value<std::uint64_t>(static_cast<std::uint64_t>(piece));
    w.value<std::uint64_t>(st.count);
    w.array(st.records);
  }, kPiecesVersion);
  return out;
}

std::string write_checkpoint_index(const std::string& dir, const DemSystem::LocalState& st, const DemSettings& s,
                                   const FlowState* flow, std::span<const CheckpointPiece> pieces) {
  return write_checkpoint_file(dir, st.step, kIndexMagic, [&](Writer& w) {
    w.value<std::uint64_t>(s.materials.size());
    w.value<std::uint64_t>(s.walls.size());
    w.value(st.step);
    w.value(st.rebuilds);
    w.value(st.time);
    w.value(st.total);
    w.value<std::uint64_t>(pieces.size());
    for (const CheckpointPiece& p : pieces) {
      w.value(p.count);
      w.raw(p.bounds.min.data(), 3 * sizeof(double));
      w.raw(p.bounds.max.data(), 3 * sizeof(double));
      w.value(p.dissipated);
    }
    put_flow(w, flow);
  }, kIndexVersion);
}

bool is_checkpoint_index(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char got[12] = {};
  return in.read(got, sizeof got) && std::memcmp(got, kIndexMagic, sizeof got) == 0;
}

DemSystem::LocalState read_checkpoint_pieces(const std::string& path, const DemSettings& s, FlowState* flow,
                                             const std::function<bool(Vec3)>& keep, const Box& box) {
  using L = DemSystem::LocalState;
  DemSystem::LocalState st;
  std::vector<CheckpointPiece> pieces;
  read_checkpoint_file(path, kIndexMagic, [&](Reader& r, std::uint32_t version) {
    const auto nm = r.value<std::uint64_t>(), nw = r.value<std::uint64_t>();
    if (nm != s.materials.size() || nw != s.walls.size())
      throw Error(path + ": the checkpoint was written for a scene with " + std::to_string(nm) + " materials and " +
                  std::to_string(nw) + " walls, this scene has " + std::to_string(s.materials.size()) + " and " +
                  std::to_string(s.walls.size()));
    st.step = r.value<std::uint64_t>();
    st.rebuilds = r.value<std::uint64_t>();
    st.time = r.value<double>();
    st.total = r.value<std::uint64_t>();
    const auto n = r.value<std::uint64_t>();
    const std::uint64_t kPieceBytes = 8 + (version >= 2 ? 7 : 6) * sizeof(double);
    if (n == 0 || n > kMaxPieces || n > r.left() / kPieceBytes) throw Error(path + ": damaged checkpoint index (piece count)");
    pieces.resize(n);
    std::uint64_t sum = 0;
    for (CheckpointPiece& p : pieces) {
      p.count = r.value<std::uint64_t>();
      r.raw(p.bounds.min.data(), 3 * sizeof(double));
      r.raw(p.bounds.max.data(), 3 * sizeof(double));
      if (version >= 2) p.dissipated = r.value<double>();
      st.dissipated += p.dissipated;  // the whole ledger (a restore gives it to the first process)
      if (p.count >= 0x80000000ull) throw Error(path + ": damaged checkpoint index (a piece's count)");
      sum += p.count;
    }
    if (sum != st.total) throw Error(path + ": damaged checkpoint index (the pieces' counts do not add up)");
    FlowState f = get_flow(r);
    if (flow) *flow = std::move(f);
    return 0;
  }, kIndexVersion, 1);
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const CheckpointPiece& p = pieces[k];
    bool meets = p.count > 0;
    for (int a = 0; a < 3; ++a)
      meets = meets && !(p.bounds.max[a] < box.min[a]) && !(p.bounds.min[a] > box.max[a]);
    if (!meets) continue;
    const std::string file = piece_path(path, k);
    read_checkpoint_file(file, kPieceMagic, [&](Reader& r) {
      const auto step = r.value<std::uint64_t>(), index = r.value<std::uint64_t>(), count = r.value<std::uint64_t>();
      if (step != st.step || index != k || count != p.count)
        throw Error(file + ": this piece belongs to another checkpoint (step " + std::to_string(step) + ", piece " +
                    std::to_string(index) + ", " + std::to_string(count) + " particles; the index says step " +
                    std::to_string(st.step) + ", piece " + std::to_string(k) + ", " + std::to_string(p.count) + ")");
      std::vector<double> records;
      r.array(records);
      // This process's particles of the piece, record by record.
      std::uint64_t seen = 0;
      for (std::size_t q = 0; q < records.size(); ++seen) {
        const std::size_t len = L::record_length(records, q);
        if (len == 0) throw Error(file + ": damaged checkpoint piece (a particle's record)");
        if (keep({records[q], records[q + 1], records[q + 2]})) {
          st.records.insert(st.records.end(), records.begin() + static_cast<std::ptrdiff_t>(q),
                            records.begin() + static_cast<std::ptrdiff_t>(q + len));
          ++st.count;
        }
        q += len;
      }
      if (seen != count) throw Error(file + ": damaged checkpoint piece (its count and its records differ)");
      return 0;
    }, kPiecesVersion, kPiecesVersion);
  }
  return st;
}

DemSystem::State read_checkpoint(const std::string& path, const DemSettings& s, FlowState* flow) {
  return read_checkpoint_file(
      path, kMagic,
      [&](Reader& r, std::uint32_t version) {
        DemSystem::State st = get_spheres(r, version, s, path);
        FlowState f = version >= 3 ? get_flow(r) : FlowState{};
        if (flow) *flow = std::move(f);
        return st;
      },
      kSphereVersion, 1);
}

std::string write_mesh_checkpoint(const std::string& dir, const MeshSystem::State& st, const MeshSystem& sys) {
  return write_checkpoint_file(dir, st.step, kMeshMagic, [&](Writer& w) {
    put_bodies(w, st, sys);
    w.value(st.dissipated);
  }, kMeshVersion);
}

MeshSystem::State read_mesh_checkpoint(const std::string& path, const MeshSystem& sys) {
  return read_checkpoint_file(path, kMeshMagic, [&](Reader& r, std::uint32_t version) {
    MeshSystem::State st = get_bodies(r, sys, path, version >= 2);
    if (version >= 2) st.dissipated = r.value<double>();
    return st;
  }, kMeshVersion, 1);
}

std::string write_world_checkpoint(const std::string& dir, const World::State& st, const World& world,
                                   const FlowState* flow) {
  return write_checkpoint_file(dir, st.spheres.step, kWorldMagic, [&](Writer& w) {
    put_section(w, kSpheresSection);
    put_spheres(w, st.spheres, world.spheres().settings());
    put_section(w, kBodiesSection);
    put_bodies(w, st.bodies, world.bodies());
    put_section(w, kContactsSection);
    w.value<std::uint64_t>(st.contacts.size());
    for (const auto& c : st.contacts) {
      w.value(c.sphere), w.value(c.body), w.value(c.triangle);
      for (double v : {c.point[0], c.point[1], c.point[2], c.normal[0], c.normal[1], c.normal[2], c.overlap,
                       c.spring[0], c.spring[1], c.spring[2]})
        w.value(v);
    }
    put_section(w, kFlowSection);
    put_flow(w, flow);
    put_section(w, kEnergySection);
    w.value(st.bodies.dissipated);
    w.value(st.coupling_dissipated);
    w.array(st.wall_work);
    w.array(st.wall_power);
    w.value<std::uint8_t>(fluid_kind(world));
    w.value<std::uint8_t>(world.fire() ? 1 : 0);
    w.value<std::uint8_t>(world.vortex() ? 1 : 0);
    if (!st.fluid && !st.fire && !st.vortex) return;
    if (st.fluid) {
      put_section(w, kFluidSection);
      put_model_state(w, *st.fluid);
    }
    if (st.fire) {
      put_section(w, kFireSection);
      write_fire_state(w, *st.fire);
    }
    if (st.vortex) {
      put_section(w, kVortexSection);
      write_vortex_state(w, *st.vortex);
    }
    std::vector<double> solids;
    for (const models::Solid& b : st.solids) {
      for (const Vec3* v : {&b.centre, &b.velocity, &b.spin, &b.acceleration}) solids.insert(solids.end(), v->begin(), v->end());
      solids.push_back(b.radius);
    }
    w.array(solids);
  }, kWorldVersion);
}

World::State read_world_checkpoint(const std::string& path, const World& world, FlowState* flow) {
  return read_checkpoint_file(path, kWorldMagic, [&](Reader& r, std::uint32_t version) {
    World::State st;
    expect_section(r, kSpheresSection, path);
    st.spheres = get_spheres(r, version >= 3 ? 4 : 3, world.spheres().settings(), path);
    expect_section(r, kBodiesSection, path);
    st.bodies = get_bodies(r, world.bodies(), path, version >= 3);
    if (st.spheres.step != st.bodies.step)
      throw Error(path + ": damaged checkpoint (the spheres and the bodies are at different steps)");
    expect_section(r, kContactsSection, path);
    const auto n = r.value<std::uint64_t>();
    constexpr std::uint64_t kContactBytes = 3 * 4 + 10 * 8;
    if (n > r.left() / kContactBytes) throw Error(path + ": truncated checkpoint");
    st.contacts.resize(n);
    for (auto& c : st.contacts) {
      c.sphere = r.value<std::uint32_t>(), c.body = r.value<std::uint32_t>(), c.triangle = r.value<std::uint32_t>();
      for (double* v : {&c.point[0], &c.point[1], &c.point[2], &c.normal[0], &c.normal[1], &c.normal[2], &c.overlap,
                        &c.spring[0], &c.spring[1], &c.spring[2]})
        *v = r.value<double>();
      if (c.body >= world.bodies().bodies().size())
        throw Error(path + ": damaged checkpoint (a sphere–body contact names body " + std::to_string(c.body) + ")");
    }
    FlowState f;
    if (version >= 2) {
      expect_section(r, kFlowSection, path);
      f = get_flow(r);
    }
    if (flow) *flow = std::move(f);
    if (version >= 3) {
      expect_section(r, kEnergySection, path);
      st.bodies.dissipated = r.value<double>();
      st.coupling_dissipated = r.value<double>();
      r.array(st.wall_work);
      r.array(st.wall_power);
    }
    const std::uint8_t kind = version >= 4 ? r.value<std::uint8_t>() : 0;
    if (kind != fluid_kind(world))
      throw Error(path + ": the checkpoint holds " + kFluidKinds[std::min<std::uint8_t>(kind, 3)] + ", this scene " +
                  kFluidKinds[fluid_kind(world)]);
    const bool fire = version >= 4 && r.value<std::uint8_t>() != 0;
    if (fire != (world.fire() != nullptr))
      throw Error(path + (fire ? ": the checkpoint holds fire, this scene none" : ": this scene has fire, the checkpoint none"));
    const bool vortex = version >= 4 && r.value<std::uint8_t>() != 0;
    if (vortex != (world.vortex() != nullptr))
      throw Error(path + (vortex ? ": the checkpoint holds vortons, this scene none" : ": this scene has vortons, the checkpoint none"));
    if (kind != 0) {
      expect_section(r, kFluidSection, path);
      st.fluid = get_model_state(r, world.fluid_particles()->size(), path);
    }
    if (fire) {
      expect_section(r, kFireSection, path);
      st.fire = read_fire_state(r, world.fire()->settings().emitters.size());
    }
    if (vortex) {
      expect_section(r, kVortexSection, path);
      st.vortex = read_vortex_state(r, world.vortex()->vortons().size(), world.vortex()->settings().passive.emitters.size(), path);
    }
    if (kind != 0 || fire || vortex) {
      std::vector<double> solids;
      r.array(solids);
      if (solids.size() % kSolidDoubles != 0) throw Error(path + ": damaged checkpoint (the fluid's solids)");
      st.solids.resize(solids.size() / kSolidDoubles);
      for (std::size_t k = 0; k < st.solids.size(); ++k) {
        const double* v = solids.data() + kSolidDoubles * k;
        models::Solid& b = st.solids[k];
        for (int a = 0; a < 3; ++a)
          b.centre[a] = v[a], b.velocity[a] = v[3 + a], b.spin[a] = v[6 + a], b.acceleration[a] = v[9 + a];
        b.radius = v[12];
      }
    }
    return st;
  }, kWorldVersion, 1);
}

}  // namespace cascade
