// The device backends emulated on the host (host_emulation.hpp): the bodies through host_launch
// on copies of the arrays.
#include "cascade/gpu/host_emulation.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <type_traits>

#include "cascade/core/csr_bodies.hpp"
#include "cascade/core/host_launch.hpp"
#include "cascade/grid/uniform_grid.hpp"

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
constexpr auto model_arrays = [](const auto& host, auto& dev, auto&& f) { models::for_each_array(host, dev, f); };

// A model's kick pass: kick_drift_particle and moved2 on every particle.
template <class Result, class View>
Result kick_model(const View& dev, const models::KickDriftConstants& k) {
  Result r{dev.n, 0.0};
  const double* now[3] = {dev.p.x, dev.p.y, dev.p.z};
  const double* ref[3] = {dev.x0, dev.y0, dev.z0};
  host_launch(dev.n, [&](std::size_t i) {
    if (models::kick_drift_particle(i, dev.p, k)) r.wrong = std::min(r.wrong, i);
    r.max_move2 = std::max(r.max_move2, models::moved2(i, now, ref, dev.period));
  });
  return r;
}

// After a rebuild: the slots' ids and the list's positions.
template <class View>
void copy_order(const View& dev, std::uint32_t* id, double* x0, double* y0, double* z0) {
  const std::size_t n = dev.n;
  std::copy(dev.id, dev.id + n, id);
  std::copy(dev.x0, dev.x0 + n, x0), std::copy(dev.y0, dev.y0 + n, y0), std::copy(dev.z0, dev.z0 + n, z0);
}

// The exclusive scan of counts[0, n) into begin[0, n] (the device's CUB scan).
void exclusive_scan(const std::vector<std::uint32_t>& counts, std::size_t n, std::vector<std::uint32_t>& begin) {
  begin.assign(n + 1, 0);
  for (std::size_t s = 0; s < n; ++s) begin[s + 1] = begin[s] + counts[s];
}

}  // namespace

template <class View>
void HostSortedRows::rebuild(View& dev, const GridLayout& layout, double reach) {
  const std::size_t n = dev.n;
  const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
  models::ParticleArrays& p = dev.p;
  key_.resize(n), order_.resize(n);
  host_launch(n, [&](std::size_t i) { key_[i] = cell_key(layout, p.x[i], p.y[i], p.z[i]), order_[i] = static_cast<std::uint32_t>(i); });
  std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return key_[a] < key_[b]; });
  scratch_.resize(n);
  for (double* a : {p.x, p.y, p.z, p.vx, p.vy, p.vz, p.ax, p.ay, p.az}) {
    host_launch(n, [&](std::size_t s) { scratch_[s] = a[order_[s]]; });
    std::copy(scratch_.begin(), scratch_.end(), a);
  }
  old_id_.assign(dev.id, dev.id + n);
  id_.resize(n), sorted_key_.resize(n);
  host_launch(n, [&](std::size_t s) { id_[s] = old_id_[order_[s]], sorted_key_[s] = key_[order_[s]]; });
  first_.assign(cells, kEmptyCell), last_.assign(cells, kEmptyCell);
  host_launch(n, [&](std::size_t s) {
    mark_cell_bounds(static_cast<std::uint32_t>(s), sorted_key_.data(), static_cast<std::uint32_t>(n), first_.data(), last_.data());
  });
  const GridView grid{layout, first_.data(), last_.data(), p.x, p.y, p.z, static_cast<std::uint32_t>(n)};
  const double reach2 = reach * reach;
  count_.resize(n);
  host_launch(n, [&](std::size_t s) { count_[s] = count_partners<true>(grid, static_cast<std::uint32_t>(s), reach2); });
  exclusive_scan(count_, n, row_begin_);
  partner_.resize(row_begin_[n]);
  host_launch(n, [&](std::size_t s) {
    write_partners<true>(grid, static_cast<std::uint32_t>(s), reach2, row_begin_[s], partner_.data());
  });
  const double* now[3] = {p.x, p.y, p.z};
  for (int a = 0; a < 3; ++a) ref_[a].assign(now[a], now[a] + n);
  dev.id = id_.data(), dev.row_begin = row_begin_.data(), dev.partner = partner_.data();
  dev.entries = row_begin_[n];
  dev.x0 = ref_[0].data(), dev.y0 = ref_[1].data(), dev.z0 = ref_[2].data();
}

const char* HostDemBackend::name() const { return "host emulation (the device's bodies through host_launch)"; }

void HostDemBackend::size_scratch() {
  entry_.assign(12 * std::size_t{dev_.entries} + 1, -1.0);
  entry_dissipated_.assign(std::size_t{dev_.entries} + 1, -1.0), dissipated_.assign(std::size_t{dev_.n} + 1, -1.0);
  dev_.entry = entry_.data(), dev_.entry_dissipated = entry_dissipated_.data(), dev_.dissipated = dissipated_.data();
}

void HostDemBackend::upload(const dem::StepView& view) {
  copy_in(view, dev_, buffers_, dem_arrays);
  size_scratch();
  ++uploads;
}

void HostDemBackend::download(const dem::StepView& view) { copy_out(view, dev_, dem_arrays); }

void HostDemBackend::bounds(double lo[3], double hi[3]) {
  const std::size_t n = dev_.n;
  const Box box = bounding_box({dev_.p.x, n}, {dev_.p.y, n}, {dev_.p.z, n});
  for (int a = 0; a < 3; ++a) lo[a] = box.min[a], hi[a] = box.max[a];
}

void HostDemBackend::rebuild(const GridLayout& layout, double cutoff2, double skin) {
  // The CUDA backend's steps (device_dem.cu), one body call per element (dem_list_bodies.hpp).
  ++rebuilds;
  const std::size_t n = dev_.n;
  // 1. The springs that are set, by the old list.
  count_.resize(n);
  host_launch(n, [&](std::size_t i) { count_[i] = dem::history_count(i, dev_, dev_.id); });
  exclusive_scan(count_, n, hist_begin_);
  hist_key_.resize(hist_begin_[n]), hist_xi_.resize(3 * std::size_t{hist_begin_[n]});
  host_launch(n, [&](std::size_t i) { dem::history_write(i, dev_, dev_.id, hist_begin_.data(), hist_key_.data(), hist_xi_.data()); });
  // 2. The sort into grid order: every particle array, the materials and the ids gathered.
  dem::ParticleState& p = dev_.p;
  key_.resize(n), order_.resize(n);
  host_launch(n, [&](std::size_t i) { key_[i] = cell_key(layout, p.x[i], p.y[i], p.z[i]), order_[i] = static_cast<std::uint32_t>(i); });
  std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return key_[a] < key_[b]; });
  const double* from[18] = {p.x,  p.y,  p.z,  p.vx, p.vy, p.vz, p.wx,     p.wy,       p.wz,
                            p.fx, p.fy, p.fz, p.tx, p.ty, p.tz, p.radius, p.inv_mass, p.inv_inertia};
  scratch_.resize(n);
  for (int a = 0; a < 18; ++a) {  // (through the scratch: after a rebuild here from[a] is particle_[a])
    host_launch(n, [&](std::size_t s) { scratch_[s] = from[a][order_[s]]; });
    particle_[a].assign(scratch_.begin(), scratch_.end());
  }
  double** to[15] = {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz};
  for (int a = 0; a < 15; ++a) *to[a] = particle_[a].data();
  p.radius = particle_[15].data(), p.inv_mass = particle_[16].data(), p.inv_inertia = particle_[17].data();
  const std::vector<std::int32_t> material(p.material, p.material + n);
  const std::vector<std::uint32_t> id(dev_.id, dev_.id + n);
  material_.resize(n), id_.resize(n), sorted_key_.resize(n);
  host_launch(n, [&](std::size_t s) { material_[s] = material[order_[s]], id_[s] = id[order_[s]], sorted_key_[s] = key_[order_[s]]; });
  p.material = material_.data(), dev_.id = id_.data();
  // 3. The half list: the pairs, each row by partner id.
  const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
  first_.assign(cells, kEmptyCell), last_.assign(cells, kEmptyCell);
  host_launch(n, [&](std::size_t s) {
    mark_cell_bounds(static_cast<std::uint32_t>(s), sorted_key_.data(), static_cast<std::uint32_t>(n), first_.data(), last_.data());
  });
  const dem::ListBuild b{{layout, first_.data(), last_.data(), p.x, p.y, p.z, static_cast<std::uint32_t>(n)},
                         cutoff2, dev_.id, p.radius, skin, dev_.walls, dev_.wall_active, dev_.wall_count};
  host_launch(n, [&](std::size_t i) { count_[i] = dem::pair_count(i, b); });
  exclusive_scan(count_, n, row_begin_);
  const std::uint32_t entries = row_begin_[n];
  partner_.resize(entries);
  host_launch(n, [&](std::size_t i) { dem::pair_write(i, b, row_begin_.data(), partner_.data()); });
  host_launch(n, [&](std::size_t i) { sort_row(i, row_begin_.data(), partner_.data(), [&](std::uint32_t j) { return id_[j]; }); });
  // 4. Each entry's owner; the reverse rows (a stable sort of the entries by partner), by owner id.
  owner_.resize(entries);
  host_launch(n, [&](std::size_t i) { entry_rows(i, row_begin_.data(), owner_.data()); });
  rev_.resize(entries), column_.resize(entries);
  for (std::uint32_t k = 0; k < entries; ++k) rev_[k] = k;
  std::stable_sort(rev_.begin(), rev_.end(), [&](std::uint32_t a, std::uint32_t c) { return partner_[a] < partner_[c]; });
  host_launch(entries, [&](std::size_t q) { column_[q] = partner_[rev_[q]]; });
  rev_begin_.resize(n + 1);
  host_launch(n + 1, [&](std::size_t i) { rev_begin_[i] = column_start(static_cast<std::uint32_t>(i), column_.data(), entries); });
  host_launch(n, [&](std::size_t i) { sort_row(i, rev_begin_.data(), rev_.data(), [&](std::uint32_t k) { return id_[owner_[k]]; }); });
  // 5. The springs carried, 6. the wall candidates with theirs, the list's positions.
  spring_.resize(3 * std::size_t{entries});
  host_launch(n, [&](std::size_t i) {
    dem::carry_springs(i, order_[i], id_.data(), row_begin_.data(), partner_.data(), spring_.data(), hist_begin_.data(),
                       hist_key_.data(), hist_xi_.data());
  });
  host_launch(n, [&](std::size_t i) { count_[i] = dem::wall_count(i, b); });
  exclusive_scan(count_, n, wall_begin_);
  wall_.resize(wall_begin_[n]), wall_spring_.resize(3 * std::size_t{wall_begin_[n]});
  host_launch(n, [&](std::size_t i) {
    dem::wall_write(i, order_[i], b, wall_begin_.data(), wall_.data(), wall_spring_.data(), hist_begin_.data(), hist_key_.data(),
                    hist_xi_.data());
  });
  for (int a = 0; a < 3; ++a) {
    x0_[a].resize(n);
    const double* now = a == 0 ? p.x : a == 1 ? p.y : p.z;
    host_launch(n, [&](std::size_t i) { x0_[a][i] = static_cast<float>(now[i]); });
  }
  p.x0 = x0_[0].data(), p.y0 = x0_[1].data(), p.z0 = x0_[2].data();
  dev_.entries = entries;
  dev_.row_begin = row_begin_.data(), dev_.partner = partner_.data(), dev_.owner = owner_.data();
  dev_.rev_begin = rev_begin_.data(), dev_.rev = rev_.data(), dev_.spring = spring_.data();
  dev_.wall_begin = wall_begin_.data(), dev_.wall = wall_.data(), dev_.wall_spring = wall_spring_.data();
  size_scratch();
}

StepBackend::ListSizes HostDemBackend::list_sizes() { return {dev_.entries, dev_.wall_begin[dev_.n]}; }

void HostDemBackend::download_list(const dem::StepView& view) {
  // Every array, into the host's (sized for these: list_sizes).
  dem::StepView host = view;
  dem::for_each_array(dev_, host, [&](auto* from, auto*& to, std::size_t count, bool) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(from)>>;
    if (count > 0) std::memcpy(const_cast<T*>(to), from, count * sizeof(T));
  });
}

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
  copy_in(view, dev_, buffers_, model_arrays);
  ++uploads;
}

void HostSpringMassBackend::download(const models::SpringMassView& view) { copy_out(view, dev_, model_arrays); }

models::SpringMassBackend::KickResult HostSpringMassBackend::kick(const models::KickDriftConstants& k) {
  return kick_model<KickResult>(dev_, k);
}

bool HostSpringMassBackend::rebuild(const GridLayout& layout, double reach) {
  ++rebuilds;
  rows_.rebuild(dev_, layout, reach);
  slot_of_id_.resize(dev_.n);
  host_launch(dev_.n, [&](std::size_t s) { slot_of_id_[dev_.id[s]] = static_cast<std::uint32_t>(s); });
  dev_.slot_of_id = slot_of_id_.data();
  return true;
}

void HostSpringMassBackend::download_order(std::uint32_t* id, double* x0, double* y0, double* z0) {
  copy_order(dev_, id, x0, y0, z0);
}

void HostSpringMassBackend::forces() {
  ++force_passes;
  host_launch(dev_.n, [&](std::size_t i) { models::spring_mass_own(i, dev_); });
  host_launch(dev_.n, [&](std::size_t i) { models::spring_mass_contacts(i, dev_); });
}

}  // namespace cascade::gpu

namespace cascade::gpu {

const char* HostSphBackend::name() const { return "host emulation (the device's bodies through host_launch)"; }

void HostSphBackend::upload(const models::SphView& view) {
  copy_in(view, dev_, buffers_, model_arrays);
  ++uploads;
}

void HostSphBackend::download(const models::SphView& view) { copy_out(view, dev_, model_arrays); }

models::SphBackend::KickResult HostSphBackend::kick(const models::KickDriftConstants& k) {
  return kick_model<KickResult>(dev_, k);
}

void HostSphBackend::forces(const double g[3]) {
  ++force_passes;
  host_launch(dev_.n, [&](std::size_t i) { models::sph_density(i, dev_); });
  host_launch(dev_.nb, [&](std::size_t q) { models::sph_wall_pressure(q, dev_, g); });
  host_launch(dev_.n, [&](std::size_t i) { models::sph_acceleration(i, dev_, g); });
}

bool HostSphBackend::rebuild(const GridLayout& layout, double reach) {
  // The CUDA backend's steps (device_sph.cu): the fluid's order and rows, then the wall rows
  // (count, scan, write), their transpose by a stable sort of (column, row) pairs by column, and
  // each boundary particle's start in it.
  ++rebuilds;
  rows_.rebuild(dev_, layout, reach);
  const std::size_t n = dev_.n, nb = dev_.nb;
  count_.resize(n);
  host_launch(n, [&](std::size_t i) { count_[i] = models::sph_count_wall_row(i, dev_); });
  exclusive_scan(count_, n, fb_begin_);
  const std::uint32_t entries = fb_begin_[n];
  fb_index_.resize(entries), row_of_entry_.resize(entries);
  host_launch(n, [&](std::size_t i) { models::sph_write_wall_row(i, dev_, fb_index_.data() + fb_begin_[i]); });
  host_launch(n, [&](std::size_t i) { entry_rows(i, fb_begin_.data(), row_of_entry_.data()); });
  order_.resize(entries);
  for (std::uint32_t k = 0; k < entries; ++k) order_[k] = k;
  std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return fb_index_[a] < fb_index_[b]; });
  column_.resize(entries), bf_index_.resize(entries);
  host_launch(entries, [&](std::size_t s) { column_[s] = fb_index_[order_[s]], bf_index_[s] = row_of_entry_[order_[s]]; });
  bf_begin_.resize(nb + 1);
  host_launch(nb + 1, [&](std::size_t q) {
    bf_begin_[q] = column_start(static_cast<std::uint32_t>(q), column_.data(), entries);
  });
  dev_.fb_begin = fb_begin_.data(), dev_.fb_index = fb_index_.data(), dev_.wall_entries = entries;
  dev_.bf_begin = bf_begin_.data(), dev_.bf_index = bf_index_.data();
  return true;
}

void HostSphBackend::download_order(std::uint32_t* id, double* x0, double* y0, double* z0) {
  copy_order(dev_, id, x0, y0, z0);
}

}  // namespace cascade::gpu

namespace cascade::gpu {

namespace {
// A fire view's arrays, in HostFireBackend's order.
std::array<double*, 12> fire_arrays(const models::FireView& v) {
  return {v.p.x, v.p.y, v.p.z, v.p.vx, v.p.vy, v.p.vz, v.p.ax, v.p.ay, v.p.az, v.temperature, v.age, v.lifetime};
}
}  // namespace

const char* HostFireBackend::name() const { return "host emulation (the device's bodies through host_launch)"; }

void HostFireBackend::resize(std::size_t n) {
  for (std::vector<double>& a : arrays_) a.resize(n, -1.0);
  id_.resize(n, ~0u);
  models::ParticleArrays& p = dev_.p;
  double** to[kArrays] = {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &dev_.temperature, &dev_.age, &dev_.lifetime};
  for (int a = 0; a < kArrays; ++a) *to[a] = arrays_[a].data();
  dev_.id = id_.data();
  dev_.n = static_cast<std::uint32_t>(n);
}

void HostFireBackend::upload(const models::FireView& view) {
  ++uploads;
  modes_.assign(view.modes, view.modes + view.mode_count);
  resize(view.n);
  const auto from = fire_arrays(view);
  for (int a = 0; a < kArrays; ++a) std::copy(from[a], from[a] + view.n, arrays_[a].begin());
  std::copy(view.id, view.id + view.n, id_.begin());
}

void HostFireBackend::download(const models::FireView& view) {
  const auto to = fire_arrays(view);
  for (int a = 0; a < kArrays; ++a) std::copy(arrays_[a].begin(), arrays_[a].begin() + dev_.n, to[a]);
  std::copy(id_.begin(), id_.begin() + dev_.n, view.id);
}

std::size_t HostFireBackend::move(const models::FireView& step) {
  // The device's passes (device_fire.cu): the moves, the fates with the first slot that is not
  // finite reduced, then the compaction (an exclusive scan of the keep flags, a scatter).
  ++moves;
  const models::FireView arrays = dev_;
  dev_ = step;  // the step's numbers, with this backend's arrays
  dev_.n = arrays.n, dev_.p = arrays.p, dev_.id = arrays.id;
  dev_.temperature = arrays.temperature, dev_.age = arrays.age, dev_.lifetime = arrays.lifetime;
  dev_.modes = modes_.data(), dev_.field = nullptr;
  const std::size_t n = dev_.n;
  host_launch(n, [&](std::size_t i) { models::fire_move(i, dev_); });
  std::size_t bad = n;
  keep_.resize(n);
  host_launch(n, [&](std::size_t i) {
    const models::FireFate f = models::fire_fate(i, dev_);
    if (!f.finite) bad = std::min(bad, i);
    keep_[i] = f.keep ? 1u : 0u;
  });
  if (bad < n) return bad;
  exclusive_scan(keep_, n, at_);
  const std::size_t kept = at_[n];
  scratch_.resize(n);
  for (std::vector<double>& a : arrays_) {
    host_launch(n, [&](std::size_t i) {
      if (keep_[i]) scratch_[at_[i]] = a[i];
    });
    std::copy(scratch_.begin(), scratch_.begin() + kept, a.begin());
  }
  ids_.resize(n);
  host_launch(n, [&](std::size_t i) {
    if (keep_[i]) ids_[at_[i]] = id_[i];
  });
  std::copy(ids_.begin(), ids_.begin() + kept, id_.begin());
  resize(kept);
  return n;
}

void HostFireBackend::append(const models::FireView& born) {
  ++appends;
  const std::size_t at = dev_.n;
  resize(at + born.n);
  const auto from = fire_arrays(born);
  for (int a = 0; a < kArrays; ++a) std::copy(from[a], from[a] + born.n, arrays_[a].begin() + static_cast<std::ptrdiff_t>(at));
  std::copy(born.id, born.id + born.n, id_.begin() + static_cast<std::ptrdiff_t>(at));
}

void HostFireBackend::bounds(double lo[3], double hi[3]) {
  const Box box = bounding_box(arrays_[0], arrays_[1], arrays_[2]);
  for (int a = 0; a < 3; ++a) lo[a] = box.min[a], hi[a] = box.max[a];
}

void HostFireBackend::sort(const GridLayout& layout) {
  // The device's: keys, a stable sort of (key, index) pairs, every array gathered.
  ++sorts;
  const std::size_t n = dev_.n;
  key_.resize(n), order_.resize(n);
  host_launch(n, [&](std::size_t i) {
    key_[i] = cell_key(layout, arrays_[0][i], arrays_[1][i], arrays_[2][i]), order_[i] = static_cast<std::uint32_t>(i);
  });
  std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return key_[a] < key_[b]; });
  scratch_.resize(n);
  for (std::vector<double>& a : arrays_) {
    host_launch(n, [&](std::size_t s) { scratch_[s] = a[order_[s]]; });
    std::copy(scratch_.begin(), scratch_.end(), a.begin());
  }
  ids_.resize(n);
  host_launch(n, [&](std::size_t s) { ids_[s] = id_[order_[s]]; });
  id_.swap(ids_);
  resize(n);
}

}  // namespace cascade::gpu
