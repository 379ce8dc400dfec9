#pragma once
/// \file What `cascade run` writes for the particle models (SPH, spring-mass): point frames
/// with the model's fields, the SPH wall particles, stats.csv and checkpoints. Formats:
/// docs/output.md.

#include <cstdint>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "cascade/models/fire.hpp"
#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"
#include "cascade/models/vortex.hpp"
#include "cascade/io/vtk_format.hpp"

namespace cascade {

/// particles_NNNNNN.vtp: points with id and velocity, plus density and pressure for SPH (a
/// world's fluid: fluid_NNNNNN.vtp). Returns the file name (without the directory).
std::string write_model_vtp(const std::string& dir, const models::SphSystem& system, const char* prefix = "particles",
                            VtkFormat format = VtkFormat::binary);
std::string write_model_vtp(const std::string& dir, const models::SpringMassSystem& system,
                            const char* prefix = "particles", VtkFormat format = VtkFormat::binary);
/// Fire: point data temperature [K] and age [s].
std::string write_model_vtp(const std::string& dir, const models::FireSystem& system, const char* prefix = "particles",
                            VtkFormat format = VtkFormat::binary);

/// Vortex: point data strength (|α| [m³/s]), vorticity (|α| / V [1/s]) and temperature [K];
/// PREFIX_NNNNNN.vtp (vortons_ when the particles_ frames hold the passive fire particles).
std::string write_model_vtp(const std::string& dir, const models::VortexSystem& system,
                            const std::string& prefix = "particles", VtkFormat format = VtkFormat::binary);

/// boundary.vtp: the fixed particles that make up the SPH walls.
void write_boundary_vtp(const std::string& dir, const models::SphSystem& system, VtkFormat format = VtkFormat::binary);

/// stats.csv of a model run: step,time,kinetic,potential, then the model's columns
/// (SPH: max_density_error,mean_density_error,max_speed; spring-mass: elastic,contacts,
/// max_overlap; fire: particles,emitted,mean_temperature,max_temperature), then one column per
/// probe value.
class ModelStatsCsv {
 public:
  ModelStatsCsv(const std::string& dir, bool append, const models::SphSystem&, const std::vector<std::string>& probes);
  ModelStatsCsv(const std::string& dir, bool append, const models::SpringMassSystem&,
                const std::vector<std::string>& probes);
  ModelStatsCsv(const std::string& dir, bool append, const models::FireSystem&, const std::vector<std::string>& probes);
  /// Vortex: step,time,vortons,strength_x,strength_y,strength_z,max_speed, then the probes.
  ModelStatsCsv(const std::string& dir, bool append, const models::VortexSystem&, const std::vector<std::string>& probes);
  void write(const models::VortexSystem& system, std::span<const double> probes);
  void write(const models::SphSystem& system, std::span<const double> probes);
  void write(const models::FireSystem& system, std::span<const double> probes);
  void write(const models::SpringMassSystem& system, std::span<const double> probes);

 private:
  void row(std::uint64_t step, double time, std::span<const double> values, std::span<const double> probes);
  std::ofstream out_;
};

/// DIR/checkpoint_NNNNNN.bin with a model's particles (magic CASCADE-SPH or CASCADE-SPRM);
/// read back only for a scene of the same kind and particle count.
std::string write_model_checkpoint(const std::string& dir, const models::ModelState& state, bool sph);
[[nodiscard]] models::ModelState read_model_checkpoint(const std::string& path, std::size_t particles, bool sph);

/// The same for fire (magic CASCADE-FIRE): the living particles, their temperatures, ages and
/// lifetimes, and every emitter's generator; refused by a scene with other emitters.
std::string write_fire_checkpoint(const std::string& dir, const models::FireSystem::State& state);
[[nodiscard]] models::FireSystem::State read_fire_checkpoint(const std::string& path, std::size_t emitters);

/// The same for vortons (magic CASCADE-VORT), with their passive fire particles if any.
std::string write_vortex_checkpoint(const std::string& dir, const models::VortexSystem::State& state);
[[nodiscard]] models::VortexSystem::State read_vortex_checkpoint(const std::string& path, std::size_t vortons,
                                                                 std::size_t emitters);

}  // namespace cascade
