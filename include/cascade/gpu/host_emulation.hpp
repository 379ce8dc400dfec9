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
#include "cascade/models/fire_backend.hpp"
#include "cascade/models/sph_backend.hpp"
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
  [[nodiscard]] bool can_rebuild() const override { return true; }
  void bounds(double lo[3], double hi[3]) override;
  void rebuild(const GridLayout& layout, double cutoff2, double skin) override;
  [[nodiscard]] ListSizes list_sizes() override;
  void download_list(const dem::StepView& view) override;
  int uploads = 0, kicks = 0, force_passes = 0, rebuilds = 0;  ///< calls so far (the tests count them)

 private:
  template <bool kSecond, bool kFirst, bool kWrap>
  KickResult run_kick(const dem::KickConstants& k);
  void size_scratch();  // entry_, entry_dissipated_, dissipated_ for the view's list
  dem::StepView dev_{};
  std::vector<std::vector<double>> buffers_;
  std::vector<double> entry_, entry_dissipated_, dissipated_;
  // What a rebuild here makes (the view then points at these) and its scratch.
  std::vector<double> particle_[18], spring_, wall_spring_, hist_xi_, scratch_;
  std::vector<float> x0_[3];
  std::vector<std::int32_t> material_;
  std::vector<std::uint32_t> id_, row_begin_, partner_, owner_, rev_begin_, rev_, column_, wall_begin_, wall_, hist_begin_,
      hist_key_, count_, key_, sorted_key_, order_, first_, last_;
};

// A model backend's rebuild of its particles' grid order and full Verlet rows, as the CUDA
// backends make them (one body call per element): keys, a stable sort, every particle array and
// the ids gathered, the cells' bounds, the rows counted, scanned and written, their positions.
// For a view with n, p, id, row_begin, partner, entries and x0, y0, z0, which then point here.
class HostSortedRows {
 public:
  template <class View>
  void rebuild(View& dev, const GridLayout& layout, double reach);

 private:
  std::vector<std::uint32_t> id_, row_begin_, partner_, key_, sorted_key_, order_, first_, last_, count_, old_id_;
  std::vector<double> ref_[3], scratch_;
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
  HostSortedRows rows_;
  std::vector<std::uint32_t> slot_of_id_;  // a rebuild's (the view then points at it)
};

class HostSphBackend final : public models::SphBackend {
 public:
  [[nodiscard]] const char* name() const override;
  void upload(const models::SphView& view) override;
  void download(const models::SphView& view) override;
  KickResult kick(const models::KickDriftConstants& k) override;
  void forces(const double g[3]) override;
  bool rebuild(const GridLayout& layout, double reach) override;
  void download_order(std::uint32_t* id, double* x0, double* y0, double* z0) override;
  int uploads = 0, force_passes = 0, rebuilds = 0;

 private:
  models::SphView dev_{};
  std::vector<std::vector<double>> buffers_;
  HostSortedRows rows_;
  // A rebuild's wall rows, both ways (the view then points at them), and their scratch.
  std::vector<std::uint32_t> fb_begin_, fb_index_, bf_begin_, bf_index_, count_, row_of_entry_, order_, column_;
};

class HostFireBackend final : public models::FireBackend {
 public:
  [[nodiscard]] const char* name() const override;
  void upload(const models::FireView& view) override;
  void download(const models::FireView& view) override;
  [[nodiscard]] std::uint32_t size() const override { return dev_.n; }
  std::size_t move(const models::FireView& step) override;
  void append(const models::FireView& born) override;
  void bounds(double lo[3], double hi[3]) override;
  void sort(const GridLayout& layout) override;
  int uploads = 0, moves = 0, appends = 0, sorts = 0;

 private:
  void resize(std::size_t n);  // every array to n (the view then points at them)
  models::FireView dev_{};
  static constexpr int kArrays = 12;  // x … az, temperature, age, lifetime
  std::vector<double> arrays_[kArrays], scratch_;
  std::vector<std::uint32_t> id_, ids_, keep_, at_, key_, order_;
  std::vector<models::FireMode> modes_;
};

}  // namespace cascade::gpu
