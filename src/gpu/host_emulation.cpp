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
  dev_.entry = entry_.data();
  dev_.entry_dissipated = nullptr, dev_.dissipated = nullptr;  // no ledger on a backend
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

void HostDemBackend::forces() {
  ++force_passes;
  host_launch(dev_.entries, [&](std::size_t k) { dem::pair_entry<false>(k, dev_); });
  host_launch(dev_.n, [&](std::size_t i) { dem::particle_sums<false>(i, dev_); });
}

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

void HostSpringMassBackend::forces() {
  ++force_passes;
  host_launch(dev_.n, [&](std::size_t i) { models::spring_mass_own(i, dev_); });
  host_launch(dev_.n, [&](std::size_t i) { models::spring_mass_contacts(i, dev_); });
}

}  // namespace cascade::gpu
