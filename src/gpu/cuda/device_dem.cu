// The sphere DEM step on a CUDA device (StepBackend, dem/step_backend.hpp): memory, copies and
// launches only. Every thread runs one of dem/dem_bodies.hpp's bodies — the functions the CPU's
// pairs strategy and the gpu-host tests run — so the device does the CPU's arithmetic in the
// CPU's order (device code is compiled with --fmad=false).
#include <cuda_runtime.h>

#include <cstdint>
#include <type_traits>
#include <memory>
#include <string>

#include "cascade/core/csr_bodies.hpp"
#include "cascade/dem/step_backend.hpp"
#include "device_mirror.cuh"

namespace cascade::gpu::cuda {

namespace {

template <bool kSecond, bool kFirst, bool kWrap>
__global__ void kick_kernel(dem::StepView v, dem::KickConstants k, KickReduced* out) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  dem::KickOutcome o{false, false, 0.0};
  if (i < v.n) o = dem::kick_particle<kSecond, kFirst, kWrap>(i, v.p, k);
  reduce_kick(out, i, o.stop, o.outside, o.move2);
}

template <bool kLedger>
__global__ void pair_kernel(dem::StepView v) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < v.entries) dem::pair_entry<kLedger>(k, v);
}

template <bool kLedger>
__global__ void sums_kernel(dem::StepView v) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < v.n) dem::particle_sums<kLedger>(i, v);
}

class DeviceDem final : public StepBackend {
 public:
  explicit DeviceDem(std::string name) : name_(std::move(name)) {
    check(cudaStreamCreate(&stream_), "stream");
  }
  ~DeviceDem() override { cudaStreamDestroy(stream_); }
  DeviceDem(const DeviceDem&) = delete;
  DeviceDem& operator=(const DeviceDem&) = delete;

  [[nodiscard]] const char* name() const override { return name_.c_str(); }

  void upload(const dem::StepView& host) override {
    mirror_.upload(host, for_each, stream_);
    candidates_ = host.wall_begin[host.n];
    size_scratch();
  }

  void download(const dem::StepView& host) override { mirror_.download(host, for_each, stream_); }

  KickResult kick(bool second_half, bool first_half, bool wrap, const dem::KickConstants& k) override {
    KickReduced* reduced = reduction_.reset(mirror_.dev.n, stream_);
    const unsigned blocks = blocks_for(mirror_.dev.n);
    const dem::StepView& v = mirror_.dev;
    if (blocks > 0) {
      if (second_half && first_half)
        wrap ? kick_kernel<true, true, true><<<blocks, kBlock, 0, stream_>>>(v, k, reduced)
             : kick_kernel<true, true, false><<<blocks, kBlock, 0, stream_>>>(v, k, reduced);
      else if (second_half)
        wrap ? kick_kernel<true, false, true><<<blocks, kBlock, 0, stream_>>>(v, k, reduced)
             : kick_kernel<true, false, false><<<blocks, kBlock, 0, stream_>>>(v, k, reduced);
      else
        wrap ? kick_kernel<false, true, true><<<blocks, kBlock, 0, stream_>>>(v, k, reduced)
             : kick_kernel<false, true, false><<<blocks, kBlock, 0, stream_>>>(v, k, reduced);
      check(cudaGetLastError(), "kick");
    }
    KickResult r{};
    reduction_.read(stream_, r.blown, r.outside, r.max_move2);
    return r;
  }

  void forces(bool ledger) override {
    const dem::StepView& v = mirror_.dev;
    if (v.entries > 0)
      ledger ? pair_kernel<true><<<blocks_for(v.entries), kBlock, 0, stream_>>>(v)
             : pair_kernel<false><<<blocks_for(v.entries), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "pairs");
    if (v.n > 0)
      ledger ? sums_kernel<true><<<blocks_for(v.n), kBlock, 0, stream_>>>(v)
             : sums_kernel<false><<<blocks_for(v.n), kBlock, 0, stream_>>>(v);
    check(cudaGetLastError(), "sums");
  }

  void download_dissipated(double* dissipated) override {
    const dem::StepView& v = mirror_.dev;
    check(cudaMemcpyAsync(dissipated, v.dissipated, v.n * sizeof(double), cudaMemcpyDeviceToHost, stream_), "ledger");
    check(cudaStreamSynchronize(stream_), "ledger");
  }

  [[nodiscard]] bool can_rebuild() const override { return true; }

  void bounds(double lo[3], double hi[3]) override {
    const dem::StepView& v = mirror_.dev;
    scalars_.reserve(6 * sizeof(unsigned long long));
    device_bounds(v.p.x, v.p.y, v.p.z, v.n, static_cast<unsigned long long*>(scalars_.p), stream_, lo, hi);
  }

  void rebuild(const GridLayout& layout, double cutoff2, double skin) override {
    // dem_list_bodies.hpp's steps, one thread per element; the view then points at what this made.
    dem::StepView& v = mirror_.dev;
    const std::uint32_t n = v.n;
    constexpr std::size_t u32 = sizeof(std::uint32_t);
    for (DeviceBytes* b : {&count_, &hist_begin_, &key_, &index_, &sorted_key_, &order_, &row_begin_, &rev_begin_, &wall_begin_})
      b->reserve((std::size_t{n} + 1) * u32);
    auto* count = static_cast<std::uint32_t*>(count_.p);
    // 1. The springs that are set, by the old list.
    const dem::StepView old = v;
    const std::uint32_t* old_id = v.id;
    launch(n + 1, stream_, "history counts", [=] __device__(std::uint32_t i) {
      count[i] = i < n ? dem::history_count(i, old, old_id) : 0u;
    });
    auto* hist_begin = static_cast<std::uint32_t*>(hist_begin_.p);
    const std::uint32_t kept = exclusive_scan(count, hist_begin, n, temp_, stream_);
    hist_key_.reserve(std::size_t{kept} * u32), hist_xi_.reserve(3 * sizeof(double) * std::size_t{kept});
    auto* hist_key = static_cast<std::uint32_t*>(hist_key_.p);
    auto* hist_xi = static_cast<double*>(hist_xi_.p);
    launch(n, stream_, "history", [=] __device__(std::uint32_t i) { dem::history_write(i, old, old_id, hist_begin, hist_key, hist_xi); });
    // 2. The sort: keys, CUB's stable radix sort, every array gathered into the other set.
    const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
    auto* key = static_cast<std::uint32_t*>(key_.p);
    auto* index = static_cast<std::uint32_t*>(index_.p);
    auto* sorted_key = static_cast<std::uint32_t*>(sorted_key_.p);
    auto* order = static_cast<std::uint32_t*>(order_.p);
    launch(n, stream_, "keys", [=] __device__(std::uint32_t i) {
      key[i] = cell_key(layout, old.p.x[i], old.p.y[i], old.p.z[i]);
      index[i] = i;
    });
    radix_sort_pairs(key, sorted_key, index, order, n, cells, temp_, stream_);
    const int set = next_set_;
    next_set_ ^= 1;
    for (DeviceBytes& b : particle_[set]) b.reserve(std::size_t{n} * sizeof(double));
    material_[set].reserve(std::size_t{n} * sizeof(std::int32_t)), id_[set].reserve(std::size_t{n} * u32);
    double* to[18];
    for (int a = 0; a < 18; ++a) to[a] = static_cast<double*>(particle_[set][a].p);
    const double* from[18] = {old.p.x,  old.p.y,  old.p.z,  old.p.vx, old.p.vy, old.p.vz, old.p.wx,     old.p.wy,       old.p.wz,
                              old.p.fx, old.p.fy, old.p.fz, old.p.tx, old.p.ty, old.p.tz, old.p.radius, old.p.inv_mass, old.p.inv_inertia};
    for (int a = 0; a < 18; ++a) {
      const double* f = from[a];
      double* t = to[a];
      launch(n, stream_, "gather", [=] __device__(std::uint32_t s) { t[s] = f[order[s]]; });
    }
    auto* material = static_cast<std::int32_t*>(material_[set].p);
    auto* id = static_cast<std::uint32_t*>(id_[set].p);
    const std::int32_t* old_material = old.p.material;
    launch(n, stream_, "gather", [=] __device__(std::uint32_t s) {
      material[s] = old_material[order[s]], id[s] = old_id[order[s]];
    });
    dem::ParticleState& p = v.p;
    p = {to[0], to[1], to[2], to[3], to[4], to[5], to[6], to[7], to[8], to[9], to[10], to[11], to[12], to[13], to[14],
         to[15], to[16], to[17], material, p.x0, p.y0, p.z0};
    v.id = id;
    // 3. The half list: the pairs, each row by partner id.
    first_.reserve(cells * u32), last_.reserve(cells * u32);
    check(cudaMemsetAsync(first_.p, 0xff, cells * u32, stream_), "clear first");
    check(cudaMemsetAsync(last_.p, 0xff, cells * u32, stream_), "clear last");
    auto* first = static_cast<std::uint32_t*>(first_.p);
    auto* last = static_cast<std::uint32_t*>(last_.p);
    launch(n, stream_, "cell bounds", [=] __device__(std::uint32_t s) { mark_cell_bounds(s, sorted_key, n, first, last); });
    const dem::ListBuild b{{layout, first, last, p.x, p.y, p.z, n}, cutoff2, id, p.radius, skin, v.walls, v.wall_active, v.wall_count};
    launch(n + 1, stream_, "pair counts", [=] __device__(std::uint32_t i) { count[i] = i < n ? dem::pair_count(i, b) : 0u; });
    auto* row_begin = static_cast<std::uint32_t*>(row_begin_.p);
    const std::uint32_t entries = exclusive_scan(count, row_begin, n, temp_, stream_);
    for (DeviceBytes* e : {&partner_, &owner_, &rev_, &column_, &entry_index_, &partner_key_}) e->reserve(std::size_t{entries} * u32);
    spring_.reserve(3 * sizeof(double) * std::size_t{entries});
    auto* partner = static_cast<std::uint32_t*>(partner_.p);
    launch(n, stream_, "pairs", [=] __device__(std::uint32_t i) { dem::pair_write(i, b, row_begin, partner); });
    launch(n, stream_, "rows by id", [=] __device__(std::uint32_t i) {
      sort_row(i, row_begin, partner, [=](std::uint32_t j) { return id[j]; });
    });
    // 4. Each entry's owner; the reverse rows by a stable sort of the entries by partner, by owner id.
    auto* owner = static_cast<std::uint32_t*>(owner_.p);
    auto* rev = static_cast<std::uint32_t*>(rev_.p);
    auto* column = static_cast<std::uint32_t*>(column_.p);
    auto* entry_index = static_cast<std::uint32_t*>(entry_index_.p);
    auto* partner_key = static_cast<std::uint32_t*>(partner_key_.p);
    launch(n, stream_, "owners", [=] __device__(std::uint32_t i) { entry_rows(i, row_begin, owner); });
    launch(entries, stream_, "entries", [=] __device__(std::uint32_t k) { entry_index[k] = k, partner_key[k] = partner[k]; });
    radix_sort_pairs(partner_key, column, entry_index, rev, entries, n, temp_, stream_);
    auto* rev_begin = static_cast<std::uint32_t*>(rev_begin_.p);
    launch(n + 1, stream_, "reverse rows", [=] __device__(std::uint32_t i) { rev_begin[i] = column_start(i, column, entries); });
    launch(n, stream_, "reverse rows by id", [=] __device__(std::uint32_t i) {
      sort_row(i, rev_begin, rev, [=](std::uint32_t k) { return id[owner[k]]; });
    });
    // 5. The springs carried; 6. the wall candidates with theirs; the list's positions.
    auto* spring = static_cast<double*>(spring_.p);
    launch(n, stream_, "springs", [=] __device__(std::uint32_t i) {
      dem::carry_springs(i, order[i], id, row_begin, partner, spring, hist_begin, hist_key, hist_xi);
    });
    launch(n + 1, stream_, "wall counts", [=] __device__(std::uint32_t i) { count[i] = i < n ? dem::wall_count(i, b) : 0u; });
    auto* wall_begin = static_cast<std::uint32_t*>(wall_begin_.p);
    const std::uint32_t candidates = exclusive_scan(count, wall_begin, n, temp_, stream_);
    wall_.reserve(std::size_t{candidates} * u32), wall_spring_.reserve(3 * sizeof(double) * std::size_t{candidates});
    auto* wall = static_cast<std::uint32_t*>(wall_.p);
    auto* wall_spring = static_cast<double*>(wall_spring_.p);
    launch(n, stream_, "walls", [=] __device__(std::uint32_t i) {
      dem::wall_write(i, order[i], b, wall_begin, wall, wall_spring, hist_begin, hist_key, hist_xi);
    });
    for (DeviceBytes& r : reference_) r.reserve(std::size_t{n} * sizeof(float));
    auto* x0 = static_cast<float*>(reference_[0].p);
    auto* y0 = static_cast<float*>(reference_[1].p);
    auto* z0 = static_cast<float*>(reference_[2].p);
    const dem::ParticleState q = p;
    launch(n, stream_, "list positions", [=] __device__(std::uint32_t i) {
      x0[i] = static_cast<float>(q.x[i]), y0[i] = static_cast<float>(q.y[i]), z0[i] = static_cast<float>(q.z[i]);
    });
    p.x0 = x0, p.y0 = y0, p.z0 = z0;
    v.entries = entries, candidates_ = candidates;
    v.row_begin = row_begin, v.partner = partner, v.owner = owner, v.rev_begin = rev_begin, v.rev = rev, v.spring = spring;
    v.wall_begin = wall_begin, v.wall = wall, v.wall_spring = wall_spring;
    size_scratch();
  }

  ListSizes list_sizes() override { return {mirror_.dev.entries, candidates_}; }

  void download_list(const dem::StepView& view) override {
    dem::StepView host = view;
    dem::for_each_array(mirror_.dev, host, [&](auto* from, auto*& to, std::size_t count, bool) {
      using T = std::remove_cv_t<std::remove_pointer_t<decltype(from)>>;
      if (count > 0) check(cudaMemcpyAsync(const_cast<T*>(to), from, count * sizeof(T), cudaMemcpyDeviceToHost, stream_), "list");
    });
    check(cudaStreamSynchronize(stream_), "list");
  }

 private:
  // The per-entry and per-particle scratch of the forces pass for the view's list.
  void size_scratch() {
    dem::StepView& v = mirror_.dev;
    entry_.reserve(12 * sizeof(double) * std::size_t{v.entries});
    entry_dissipated_.reserve(sizeof(double) * std::size_t{v.entries});
    dissipated_.reserve(sizeof(double) * std::size_t{v.n});
    v.entry = static_cast<double*>(entry_.p);
    v.entry_dissipated = static_cast<double*>(entry_dissipated_.p);
    v.dissipated = static_cast<double*>(dissipated_.p);
  }
  std::string name_;
  cudaStream_t stream_{};
  KickReduction reduction_;
  static constexpr auto for_each = [](const auto& host, auto& dev, auto&& f) { dem::for_each_array(host, dev, f); };
  Mirror<dem::StepView> mirror_;
  DeviceBytes entry_, entry_dissipated_, dissipated_;
  // A rebuild's: two sets of the particles' arrays (gathered from one into the other), the list,
  // its springs and wall candidates, the history and the scratch (grown, then reused).
  DeviceBytes particle_[2][18], material_[2], id_[2];
  int next_set_ = 0;
  DeviceBytes count_, hist_begin_, hist_key_, hist_xi_, key_, index_, sorted_key_, order_, first_, last_, row_begin_, partner_,
      owner_, rev_, column_, entry_index_, partner_key_, rev_begin_, spring_, wall_begin_, wall_, wall_spring_, reference_[3],
      scalars_, temp_;
  std::uint32_t candidates_ = 0;
};

}  // namespace

std::string device_names();

std::shared_ptr<StepBackend> make_dem_backend() { return std::make_shared<DeviceDem>("cuda: " + device_names()); }

}  // namespace cascade::gpu::cuda
