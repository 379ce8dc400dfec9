#pragma once
/// \file The device backends emulated on the host: each holds its own copy of every array a
/// device would (filled with −1 beyond what was uploaded, so a missing copy shows) and runs the
/// same per-element bodies the CUDA launches run, through core/host_launch.hpp (every index,
/// backwards). What the gpu-host tests step, and what `CASCADE_GPU=host` hands a run asking for
/// the GPU (gpu_backend.hpp), so that the whole path of a GPU run — uploads, rebuilds, errors,
/// outputs, checkpoints — is checked on machines without one. Not fast: a test double.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "cascade/dem/step_backend.hpp"
#include "cascade/models/spring_mass_backend.hpp"

namespace cascade::gpu {

class HostDemBackend final : public StepBackend {
 public:
  [[nodiscard]] const char* name() const override;
  void upload(const dem::StepView& view) override;
  void download(const dem::StepView& view) override;
  KickResult kick(bool second_half, bool first_half, bool wrap, const dem::KickConstants& k) override;
  void forces(bool ledger) override;
  void download_dissipated(double* dissipated) override;
  int uploads = 0, kicks = 0, force_passes = 0;  ///< calls so far (the tests count them)

 private:
  template <bool kSecond, bool kFirst, bool kWrap>
  KickResult run_kick(const dem::KickConstants& k);
  dem::StepView dev_{};
  std::vector<std::vector<double>> buffers_;
  std::vector<double> entry_, entry_dissipated_, dissipated_;
};

class HostSpringMassBackend final : public models::SpringMassBackend {
 public:
  [[nodiscard]] const char* name() const override;
  void upload(const models::SpringMassView& view) override;
  void download(const models::SpringMassView& view) override;
  KickResult kick(const models::KickDriftConstants& k) override;
  void forces() override;
  bool rebuild(const GridLayout& layout, double reach) override;
  void download_order(std::uint32_t* id, double* x0, double* y0, double* z0) override;
  int uploads = 0, force_passes = 0, rebuilds = 0;

 private:
  models::SpringMassView dev_{};
  std::vector<std::vector<double>> buffers_;
  // What a rebuild here makes (the view then points at these): the ids in the new order, the
  // list's positions, its rows, slot_of_id; and its scratch.
  std::vector<std::uint32_t> id_, row_begin_, partner_, slot_of_id_, key_, order_, first_, last_, count_;
  std::vector<double> ref_[3], scratch_;
};

}  // namespace cascade::gpu
