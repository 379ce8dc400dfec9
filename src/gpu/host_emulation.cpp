// The device backends emulated on the host (host_emulation.hpp): the bodies through host_launch
// on copies of the arrays.
#include "cascade/gpu/host_emulation.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "cascade/core/host_launch.hpp"

namespace cascade::gpu {

namespace {

// A view's arrays copied into buffers of their own (−1 beyond them), the copy's pointers at them.
template <class View, class ForEach>
void copy_in(const View& host, View& dev, std::vector<std::vector<double>>& buffers, ForEach for_each) {
  dev = host;
  std::size_t q = 0;
  for_each(host, dev, [&](auto* from, auto*& to, std::size_t count, bool) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(from)>>;
    if (q == buffers.size()) buffers.emplace_back();
    std::vector<double>& b = buffers[q++];
    b.assign((count * sizeof(T) + sizeof(double) - 1) / sizeof(double) + 1, -1.0);
    if (count > 0) std::memcpy(b.data(), from, count * sizeof(T));
    to = reinterpret_cast<T*>(b.data());
  });
}

// What the steps changed, back into the host's arrays.
template <class View, class ForEach>
void copy_out(const View& host, View& dev, ForEach for_each) {
  for_each(host, dev, [&](auto* to, auto* from, std::size_t count, bool changes) {
    using T = std::remove_pointer_t<decltype(to)>;
    if constexpr (!std::is_const_v<T>)
      if (changes && count > 0) std::memcpy(to, from, count * sizeof(T));
  });
}

constexpr auto dem_arrays = [](const auto& host, auto& dev, auto&& f) { dem::for_each_array(host, dev, f); };
constexpr auto spring_mass_arrays = [](const auto& host, auto& dev, auto&& f) { models::for_each_array(host, dev, f); };

}  // namespace

const char* HostDemBackend::name() const { return "host emulation (the device's bodies through host_launch)"; }

void HostDemBackend::upload(const dem::StepView& view) {
  copy_in(view, dev_, buffers_, dem_arrays);
  entry_.assign(12 * std::size_t{view.entries} + 1, -1.0);
  entry_dissipated_.assign(std::size_t{view.entries} + 1, -1.0), dissipated_.assign(std::size_t{view.n} + 1, -1.0);
  dev_.entry = entry_.data(), dev_.entry_dissipated = entry_dissipated_.data(), dev_.dissipated = dissipated_.data();
  ++uploads;
}

void HostDemBackend::download(const dem::StepView& view) { copy_out(view, dev_, dem_arrays); }

template <bool kSecond, bool kFirst, bool kWrap>
StepBackend::KickResult HostDemBackend::run_kick(const dem::KickConstants& k) {
  KickResult r{dev_.n, dev_.n, 0.0};
  host_launch(dev_.n, [&](std::size_t i) {
    const dem::KickOutcome o = dem::kick_particle<kSecond, kFirst, kWrap>(i, dev_.p, k);
    if (o.stop) r.blown = std::min(r.blown, i);
    if (o.outside) r.outside = std::min(r.outside, i);
    r.max_move2 = std::max(r.max_move2, o.move2);
  });
  return r;
}

StepBackend::KickResult HostDemBackend::kick(bool second_half, bool first_half, bool wrap, const dem::KickConstants& k) {
  ++kicks;
  if (second_half && first_half) return wrap ? run_kick<true, true, true>(k) : run_kick<true, true, false>(k);
  if (second_half) return wrap ? run_kick<true, false, true>(k) : run_kick<true, false, false>(k);
  return wrap ? run_kick<false, true, true>(k) : run_kick<false, true, false>(k);
}

void HostDemBackend::forces(bool ledger) {
  ++force_passes;
  host_launch(dev_.entries, [&](std::size_t k) { ledger ? dem::pair_entry<true>(k, dev_) : dem::pair_entry<false>(k, dev_); });
  host_launch(dev_.n, [&](std::size_t i) { ledger ? dem::particle_sums<true>(i, dev_) : dem::particle_sums<false>(i, dev_); });
}

void HostDemBackend::download_dissipated(double* dissipated) { std::copy(dev_.dissipated, dev_.dissipated + dev_.n, dissipated); }

const char* HostSpringMassBackend::name() const { return "host emulation (the device's bodies through host_launch)"; }

void HostSpringMassBackend::upload(const models::SpringMassView& view) {
  copy_in(view, dev_, buffers_, spring_mass_arrays);
  ++uploads;
}

void HostSpringMassBackend::download(const models::SpringMassView& view) { copy_out(view, dev_, spring_mass_arrays); }

models::SpringMassBackend::KickResult HostSpringMassBackend::kick(const models::KickDriftConstants& k) {
  KickResult r{dev_.n, 0.0};
  const double* now[3] = {dev_.p.x, dev_.p.y, dev_.p.z};
  const double* ref[3] = {dev_.x0, dev_.y0, dev_.z0};
  host_launch(dev_.n, [&](std::size_t i) {
    if (models::kick_drift_particle(i, dev_.p, k)) r.wrong = std::min(r.wrong, i);
    r.max_move2 = std::max(r.max_move2, models::moved2(i, now, ref, dev_.period));
  });
  return r;
}

bool HostSpringMassBackend::rebuild(const GridLayout& layout, double reach) {
  // The CUDA backend's steps (device_spring_mass.cu), one body call per element.
  ++rebuilds;
  const std::size_t n = dev_.n;
  const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
  models::ParticleArrays& p = dev_.p;
  key_.resize(n), order_.resize(n);
  host_launch(n, [&](std::size_t i) { key_[i] = cell_key(layout, p.x[i], p.y[i], p.z[i]), order_[i] = static_cast<std::uint32_t>(i); });
  std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return key_[a] < key_[b]; });
  scratch_.resize(n);
  for (double* a : {p.x, p.y, p.z, p.vx, p.vy, p.vz, p.ax, p.ay, p.az}) {
    host_launch(n, [&](std::size_t s) { scratch_[s] = a[order_[s]]; });
    std::copy(scratch_.begin(), scratch_.end(), a);
  }
  std::vector<std::uint32_t> ids(dev_.id, dev_.id + n);
  id_.resize(n);
  host_launch(n, [&](std::size_t s) { id_[s] = ids[order_[s]]; });
  std::vector<std::uint32_t> sorted_key(n);
  host_launch(n, [&](std::size_t s) { sorted_key[s] = key_[order_[s]]; });
  first_.assign(cells, kEmptyCell), last_.assign(cells, kEmptyCell);
  host_launch(n, [&](std::size_t s) {
    mark_cell_bounds(static_cast<std::uint32_t>(s), sorted_key.data(), static_cast<std::uint32_t>(n), first_.data(), last_.data());
  });
  const GridView grid{layout, first_.data(), last_.data(), p.x, p.y, p.z, static_cast<std::uint32_t>(n)};
  const double reach2 = reach * reach;
  count_.resize(n);
  host_launch(n, [&](std::size_t s) { count_[s] = count_partners<true>(grid, static_cast<std::uint32_t>(s), reach2); });
  row_begin_.assign(n + 1, 0);
  for (std::size_t s = 0; s < n; ++s) row_begin_[s + 1] = row_begin_[s] + count_[s];  // the device's exclusive scan
  partner_.resize(row_begin_[n]);
  host_launch(n, [&](std::size_t s) {
    write_partners<true>(grid, static_cast<std::uint32_t>(s), reach2, row_begin_[s], partner_.data());
  });
  for (int a = 0; a < 3; ++a) ref_[a].assign((a == 0 ? p.x : a == 1 ? p.y : p.z), (a == 0 ? p.x : a == 1 ? p.y : p.z) + n);
  slot_of_id_.resize(n);
  host_launch(n, [&](std::size_t s) { slot_of_id_[id_[s]] = static_cast<std::uint32_t>(s); });
  dev_.id = id_.data(), dev_.row_begin = row_begin_.data(), dev_.partner = partner_.data();
  dev_.entries = row_begin_[n];
  dev_.x0 = ref_[0].data(), dev_.y0 = ref_[1].data(), dev_.z0 = ref_[2].data();
  dev_.slot_of_id = slot_of_id_.data();
  return true;
}

void HostSpringMassBackend::download_order(std::uint32_t* id, double* x0, double* y0, double* z0) {
  const std::size_t n = dev_.n;
  std::copy(dev_.id, dev_.id + n, id);
  std::copy(dev_.x0, dev_.x0 + n, x0), std::copy(dev_.y0, dev_.y0 + n, y0), std::copy(dev_.z0, dev_.z0 + n, z0);
}

void HostSpringMassBackend::forces() {
  ++force_passes;
  host_launch(dev_.n, [&](std::size_t i) { models::spring_mass_own(i, dev_); });
  host_launch(dev_.n, [&](std::size_t i) { models::spring_mass_contacts(i, dev_); });
}

}  // namespace cascade::gpu
