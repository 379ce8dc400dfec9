#pragma once
/// \file What `cascade run` writes: VTK XML PolyData frames with a ParaView time series,
/// the walls, stats.csv, trajectory.csv, and binary checkpoints. Formats: docs/output.md.

#include <cstdint>
#include <fstream>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/dem/particle_flow.hpp"
#include "cascade/io/contact_output.hpp"
#include "cascade/io/vtk_format.hpp"
#include "cascade/world/world.hpp"

namespace cascade {

/// particles_NNNNNN.vtp for a state (DemSystem::state(): every particle, in id order; point
/// data: id, radius, velocity, angular_velocity, force, material). Returns the file name
/// (without the directory).
/// With `fields`: also point data `stress` (9 components, row-major) and `coordination`.
std::string write_particles_vtp(const std::string& dir, const DemSystem::State& state,
                                const ContactFields* fields = nullptr, VtkFormat format = VtkFormat::binary);
/// Several processes: each writes its particles (DemSystem::owned_particles()) as
/// DIR/pieces/particles_NNNNNN_pK.vtp, then the first writes DIR/particles_NNNNNN.pvtp naming
/// the `pieces` pieces (ParaView reads it as one data set); returns the .pvtp's name. With
/// `fields` (the stress of the piece's particles; `stress` in the index) as write_particles_vtp.
void write_particles_piece(const std::string& dir, const DemSystem::State& state, int piece,
                           VtkFormat format = VtkFormat::binary, const ContactFields* fields = nullptr);
std::string write_particles_pvtp(const std::string& dir, std::uint64_t step, int pieces,
                                 VtkFormat format = VtkFormat::binary, bool stress = false);

/// particles_NNNNNN.vtp for a mesh scene (PREFIX_NNNNNN.vtp: bodies_ in a scene that also has
/// spheres): every body's triangles as polygons (cell data: id, material, fixed; point data:
/// velocity of the surface point).
std::string write_mesh_particles_vtp(const std::string& dir, const MeshSystem& system, const char* prefix = "particles",
                                     VtkFormat format = VtkFormat::binary);

/// walls.vtp: every plane wall as a quadrilateral clipped to the domain's size.
void write_walls_vtp(const std::string& dir, const DemSettings& settings, VtkFormat format = VtkFormat::binary);
void write_walls_vtp(const std::string& dir, const std::vector<Wall>& walls, const Box& domain,
                     VtkFormat format = VtkFormat::binary);

/// particles.pvd (or another `name`), the time series ParaView opens; rewritten after every
/// frame so that it is valid even if the run stops.
class PvdSeries {
 public:
  explicit PvdSeries(std::string dir, std::string name = "particles.pvd") : dir_(std::move(dir)), name_(std::move(name)) {}
  void add(double time, const std::string& file);
  /// Resuming at `step` into the same folder: the series already there continues, its frames
  /// after `step` dropped (file names end in the step, as frame files do).
  void continue_from(std::uint64_t step);

 private:
  void write() const;

 private:
  std::string dir_, name_;
  std::vector<std::pair<double, std::string>> frames_;
};

/// Removes from DIR all but the `keep` newest checkpoints named checkpoint_NNNNNN.bin (by step),
/// never `just_written`; checkpoints of any other name (renamed by the user) stay.
void prune_checkpoints(const std::string& dir, std::uint64_t keep, const std::string& just_written);

/// Resuming at `step` into DIR: the rows of DIR/stats.csv and DIR/trajectory.csv after `step`
/// (and a last row a crash cut short) are dropped, so the resumed run appends without
/// duplicates. Files that do not exist are left alone.
void trim_outputs_after(const std::string& dir, std::uint64_t step);

/// stats.csv: step,time,kinetic,rotational,potential,elastic,contacts,max_overlap, then one
/// column per probe value (`probes`: the column names).
class StatsCsv {
 public:
  /// `dissipated`: the energy ledger's column after max_overlap (DemStats::dissipated).
  StatsCsv(const std::string& dir, bool append, const std::vector<std::string>& probes = {}, bool dissipated = false);
  /// One row (DemSystem::stats() is collective with several processes: the caller takes it).
  void write(const DemStats& stats, std::uint64_t step, double time, std::span<const double> probes = {});
  void write(const MeshSystem& system, std::span<const double> probes = {});

 private:
  /// One line; energies: kinetic, rotational, potential, elastic.
  void row(std::uint64_t step, double time, const std::array<double, 4>& energies, std::size_t contacts,
           double max_overlap, const double* dissipated, std::span<const double> probes);
  std::ofstream out_;
  bool dissipated_ = false;
};

/// trajectory.csv: step,time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz for the listed ids.
class TrajectoryCsv {
 public:
  TrajectoryCsv(const std::string& dir, std::vector<std::uint32_t> ids, bool append);
  void write(const DemSystem::State& state);
  void write(const MeshSystem& system);

 private:
  /// One line: x, y, z, v, w, f.
  void row(std::uint64_t step, double time, std::uint32_t id, const std::array<double, 12>& values);
  std::ofstream out_;
  std::vector<std::uint32_t> ids_;
};

/// Writes DIR/checkpoint_NNNNNN.bin (binary, versioned, with the neighbour list and the
/// contact history); returns its path.
/// With `flow`, the counters of the run's insertion and outlets (version 3).
std::string write_checkpoint(const std::string& dir, const DemSystem::State& state,
                             const DemSettings& settings, const FlowState* flow = nullptr);

/// Parallel checkpoints (several processes, docs/parallel.md and docs/output.md): each process
/// writes its part as DIR/checkpoint_NNNNNN.bin.pK (K its rank), then the first writes
/// DIR/checkpoint_NNNNNN.bin, the index a run resumes from, once every piece is in place: a
/// crash leaves either a whole checkpoint or none of that step.
struct CheckpointPiece {
  std::uint64_t count = 0;  ///< particles in the piece
  Box bounds{{0, 0, 0}, {0, 0, 0}};  ///< of their positions (empty piece: min > max)
  double dissipated = 0;  ///< the process's part of the energy ledger
};
[[nodiscard]] std::string checkpoint_path(const std::string& dir, std::uint64_t step);
/// Writes piece `piece` of the checkpoint whose index is `index_path`.
CheckpointPiece write_checkpoint_piece(const std::string& index_path, int piece, const DemSystem::LocalState& state);
/// Writes the index (step, counters, and every piece's count and bounds); returns its path.
std::string write_checkpoint_index(const std::string& dir, const DemSystem::LocalState& state, const DemSettings& settings,
                                   const FlowState* flow, std::span<const CheckpointPiece> pieces);
/// Whether `path` is the index of a parallel checkpoint (else a checkpoint in one file).
[[nodiscard]] bool is_checkpoint_index(const std::string& path);
/// Reads a parallel checkpoint's index and, one at a time, the pieces whose bounds meet `box`,
/// keeping the particles at positions `keep` accepts (a process's share; on one process
/// every particle). cascade::Error for a missing, truncated, foreign, mismatched or damaged
/// index or piece, naming the file.
[[nodiscard]] DemSystem::LocalState read_checkpoint_pieces(const std::string& path, const DemSettings& settings,
                                                           FlowState* flow, const std::function<bool(Vec3)>& keep,
                                                           const Box& box);

/// Reads a checkpoint written for a scene with the same materials and walls (and, without
/// insertion or outlets, particle count: the caller checks); throws cascade::Error for a
/// missing, truncated, foreign or mismatched file. `flow` receives the flow's counters (empty
/// for checkpoints before version 3).
[[nodiscard]] DemSystem::State read_checkpoint(const std::string& path, const DemSettings& settings,
                                               FlowState* flow = nullptr);

/// The same for mesh scenes: DIR/checkpoint_NNNNNN.bin with the bodies' complete state.
std::string write_mesh_checkpoint(const std::string& dir, const MeshSystem::State& state, const MeshSystem& system);
[[nodiscard]] MeshSystem::State read_mesh_checkpoint(const std::string& path, const MeshSystem& system);

/// The same for a World (spheres with mesh bodies): "CASCADE-WRLD" with the sections
/// "spheres", "bodies" and "sphere-body" (the contacts' springs), each as above.
std::string write_world_checkpoint(const std::string& dir, const World::State& state, const World& world,
                                   const FlowState* flow = nullptr);
[[nodiscard]] World::State read_world_checkpoint(const std::string& path, const World& world, FlowState* flow = nullptr);

}  // namespace cascade
