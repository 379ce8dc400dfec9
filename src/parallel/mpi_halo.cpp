// The DEM's Halo on MPI: a Cartesian split of the domain into boxes (one per process), ghost
// layers refreshed every step with the neighbouring boxes only, migration and fresh ghosts at
// neighbour-list rebuilds, boundaries moved when the particle counts drift apart.
// docs/parallel.md.
#include <mpi.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/parallel/processes.hpp"

namespace cascade {

namespace {

bool g_started = false;  // MPI_Init was called by init_processes

// Room for `total` particles before appending: a little slack on regrowth, not push_back's
// doubling (the ghosts are a few percent of the owned particles).
void reserve_for(Particles& p, std::size_t total) {
  if (total <= p.x.capacity()) return;
  const std::size_t room = total + total / 16;
  for_each_array(p, [&](AlignedVector<double>& a) { a.reserve(room); });
  p.id.reserve(room);
  p.material.reserve(room);
}

constexpr int kGhostFields = 14;    // x, v, w, radius, 1/m, 1/I, id, material
constexpr int kRefreshFields = 9;   // x, v, w

// Distance between the intervals [a0, a1] and [b0, b1] on an axis of period `period`
// (0: not periodic), over the images of the second.
double interval_gap(double a0, double a1, double b0, double b1, double period) {
  double best = std::max({0.0, b0 - a1, a0 - b1});
  if (period > 0.0)
    for (double s : {-period, period}) best = std::min(best, std::max({0.0, b0 + s - a1, a0 - (b1 + s)}));
  return best;
}

class MpiHalo final : public Halo {
 public:
  MpiHalo(const DemSettings& s, const DecompositionSettings& split)
      : domain_(s.domain), periodic_(s.periodic), threshold_(split.balance_threshold) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    int dims[3] = {split.ranks[0], split.ranks[1], split.ranks[2]};
    if (dims[0] > 0 && dims[1] > 0 && dims[2] > 0) {
      if (dims[0] * dims[1] * dims[2] != size_)
        throw Error("[parallel] ranks = [" + std::to_string(dims[0]) + ", " + std::to_string(dims[1]) + ", " +
                    std::to_string(dims[2]) + "] needs " + std::to_string(dims[0] * dims[1] * dims[2]) +
                    " processes, the run has " + std::to_string(size_));
    } else {
      MPI_Dims_create(size_, 3, dims);
    }
    for (int a = 0; a < 3; ++a) {
      dims_[a] = dims[a];
      period_[a] = periodic_[a] ? domain_.max[a] - domain_.min[a] : 0.0;
      bounds_[a].resize(static_cast<std::size_t>(dims_[a]) + 1);
      for (int k = 0; k <= dims_[a]; ++k)
        bounds_[a][static_cast<std::size_t>(k)] = domain_.min[a] + (domain_.max[a] - domain_.min[a]) * k / dims_[a];
      bounds_[a].back() = domain_.max[a];
    }
  }

  Box owned_box() const override { return box_of(rank_); }
  std::array<bool, 3> spans() const override { return {dims_[0] == 1, dims_[1] == 1, dims_[2] == 1}; }
  bool owns(double x, double y, double z) const override { return owner(x, y, z) == rank_; }

  void exchange(Particles& p, std::size_t& n_owned, CarriedHistory& h, double width) override {
    balance(p, n_owned, width);
    check_widths(width);
    migrate(p, n_owned, h);
    fetch_ghosts(p, n_owned, width);
  }

  void renumber(std::span<const std::uint32_t> from) override {
    inverse_.resize(from.size());
    for (std::size_t s = 0; s < from.size(); ++s) inverse_[from[s]] = static_cast<std::uint32_t>(s);
    for (auto& list : send_index_)
      for (std::uint32_t& i : list) i = inverse_[i];
    for (std::uint32_t& g : ghost_slot_) g = inverse_[g];
  }

  void refresh(Particles& p) override {
    // One message each way with every neighbouring box; the buffers were sized at the
    // exchange (nothing is allocated per step).
    requests_.clear();
    std::size_t offset = 0;
    for (std::size_t k = 0; k < neighbors_.size(); ++k) {
      const int count = recv_count_[k] * kRefreshFields;
      if (count > 0) {
        requests_.emplace_back();
        MPI_Irecv(recv_buffer_.data() + offset, count, MPI_DOUBLE, neighbors_[k], 7, MPI_COMM_WORLD, &requests_.back());
      }
      offset += static_cast<std::size_t>(count);
    }
    offset = 0;
    const double* field[kRefreshFields] = {p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(),
                                           p.vz.data(), p.wx.data(), p.wy.data(), p.wz.data()};
    for (std::size_t k = 0; k < neighbors_.size(); ++k) {
      double* out = send_buffer_.data() + offset;
      for (std::uint32_t i : send_index_[k])
        for (int f = 0; f < kRefreshFields; ++f) *out++ = field[f][i];
      const int count = static_cast<int>(send_index_[k].size()) * kRefreshFields;
      if (count > 0) {
        requests_.emplace_back();
        MPI_Isend(send_buffer_.data() + offset, count, MPI_DOUBLE, neighbors_[k], 7, MPI_COMM_WORLD, &requests_.back());
      }
      offset += static_cast<std::size_t>(count);
    }
    MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
    double* to[kRefreshFields] = {p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(),
                                  p.vz.data(), p.wx.data(), p.wy.data(), p.wz.data()};
    const double* in = recv_buffer_.data();
    for (std::uint32_t g : ghost_slot_)
      for (int f = 0; f < kRefreshFields; ++f) to[f][g] = *in++;
  }

  double max(double v) override {
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return v;
  }
  std::uint64_t min(std::uint64_t v) override {
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
    return v;
  }
  void sum(std::span<double> v) override {
    MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  }
  std::vector<char> gather(std::span<const char> bytes) override {
    const long long mine = static_cast<long long>(bytes.size());
    std::vector<long long> sizes(static_cast<std::size_t>(size_));
    MPI_Gather(&mine, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    std::vector<int> counts(static_cast<std::size_t>(size_)), displs(static_cast<std::size_t>(size_));
    long long total = 0;
    for (int r = 0; r < size_; ++r) {
      if (total + sizes[static_cast<std::size_t>(r)] > 2147483647LL)
        throw Error("gathering the state: more than 2 GiB on the first process");
      displs[static_cast<std::size_t>(r)] = static_cast<int>(total);
      counts[static_cast<std::size_t>(r)] = static_cast<int>(sizes[static_cast<std::size_t>(r)]);
      total += sizes[static_cast<std::size_t>(r)];
    }
    std::vector<char> all(rank_ == 0 ? static_cast<std::size_t>(total) : 0);
    MPI_Gatherv(bytes.data(), static_cast<int>(mine), MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE, 0,
                MPI_COMM_WORLD);
    return all;
  }
  std::vector<char> all_gather(std::span<const char> bytes) override {
    const long long mine = static_cast<long long>(bytes.size());
    std::vector<long long> sizes(static_cast<std::size_t>(size_));
    MPI_Allgather(&mine, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, MPI_COMM_WORLD);
    std::vector<int> counts(static_cast<std::size_t>(size_)), displs(static_cast<std::size_t>(size_));
    long long total = 0;
    for (int r = 0; r < size_; ++r) {
      if (total + sizes[static_cast<std::size_t>(r)] > 2147483647LL) throw CollectiveError("exchanging between processes: more than 2 GiB");
      displs[static_cast<std::size_t>(r)] = static_cast<int>(total);
      counts[static_cast<std::size_t>(r)] = static_cast<int>(sizes[static_cast<std::size_t>(r)]);
      total += sizes[static_cast<std::size_t>(r)];
    }
    std::vector<char> all(static_cast<std::size_t>(total));
    MPI_Allgatherv(bytes.data(), static_cast<int>(mine), MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE,
                   MPI_COMM_WORLD);
    return all;
  }
  bool root() const override { return rank_ == 0; }

  DecompositionReport figures(std::size_t n_owned_now) {
    DecompositionReport r;
    r.dims = dims_;
    double counts[2] = {double(n_owned_now), double(n_owned_now)};
    MPI_Allreduce(MPI_IN_PLACE, &counts[0], 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &counts[1], 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    r.imbalance = counts[1] > 0 ? counts[0] / (counts[1] / size_) - 1.0 : 0.0;
    r.rebalances = rebalances_;
    std::size_t sent = 0, messages = 0;
    for (const auto& list : send_index_) sent += list.size(), messages += list.empty() ? 0 : 1;
    r.halo_bytes_per_step = double(sent) * kRefreshFields * sizeof(double);
    r.messages_per_step = double(messages);
    r.ghosts = double(ghost_slot_.size());
    return r;
  }
  std::size_t owned_now() const { return owned_now_; }

 private:
  std::array<int, 3> coords_of(int r) const {
    return {r / (dims_[1] * dims_[2]), (r / dims_[2]) % dims_[1], r % dims_[2]};
  }
  Box box_of(int r) const {
    const std::array<int, 3> c = coords_of(r);
    Box b;
    for (int a = 0; a < 3; ++a) {
      b.min[a] = bounds_[a][static_cast<std::size_t>(c[a])];
      b.max[a] = bounds_[a][static_cast<std::size_t>(c[a]) + 1];
    }
    return b;
  }
  int owner(double x, double y, double z) const {
    const double v[3] = {x, y, z};
    int c[3];
    for (int a = 0; a < 3; ++a) {
      // The first inner boundary above v: boxes are [b_k, b_k+1), the last one closed.
      const auto& b = bounds_[a];
      c[a] = static_cast<int>(std::upper_bound(b.begin() + 1, b.end() - 1, v[a]) - (b.begin() + 1));
    }
    return (c[0] * dims_[1] + c[1]) * dims_[2] + c[2];
  }

  void check_widths(double width) const {
    // A box narrower than two ghost layers would need ghosts from beyond its neighbours (and,
    // on a periodic axis split in two, two images of one particle).
    static const char* axis[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      if (dims_[a] == 1) continue;
      for (int k = 0; k < dims_[a]; ++k) {
        const double w = bounds_[a][static_cast<std::size_t>(k) + 1] - bounds_[a][static_cast<std::size_t>(k)];
        if (w < 2.0 * width)
          throw Error("domain decomposition: a sub-domain is " + std::to_string(w) + " m wide along " + axis[a] +
                      ", less than twice the ghost layer (" + std::to_string(width) + " m = largest diameter + skin); " +
                      "use fewer processes along " + axis[a] + " ([parallel] ranks)");
      }
    }
  }

  // Moves the inner boundaries to the quantiles of the particle positions on each split axis
  // when max / mean - 1 of the owned counts passes the threshold (every process computes the
  // same boundaries from the same global histograms).
  void balance(const Particles& p, std::size_t n_owned, double width) {
    if (size_ == 1 || !(threshold_ >= 0.0)) return;
    double counts[2] = {double(n_owned), double(n_owned)};
    MPI_Allreduce(MPI_IN_PLACE, &counts[0], 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &counts[1], 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    if (!(counts[1] > 0) || counts[0] / (counts[1] / size_) - 1.0 <= threshold_) return;
    constexpr int kBins = 4096;
    const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
    bool moved = false;
    for (int a = 0; a < 3; ++a) {
      if (dims_[a] == 1) continue;
      const double lo = domain_.min[a], extent = domain_.max[a] - domain_.min[a];
      std::vector<double> hist(kBins, 0.0);
      for (std::size_t i = 0; i < n_owned; ++i) {
        const int b = std::clamp(static_cast<int>((pos[a][i] - lo) / extent * kBins), 0, kBins - 1);
        hist[static_cast<std::size_t>(b)] += 1.0;
      }
      MPI_Allreduce(MPI_IN_PLACE, hist.data(), kBins, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
      std::vector<double> b(bounds_[a]);
      double cumulative = 0.0;
      int k = 1;
      for (int bin = 0; bin < kBins && k < dims_[a]; ++bin) {
        const double next = cumulative + hist[static_cast<std::size_t>(bin)];
        while (k < dims_[a] && next >= counts[1] * k / dims_[a]) {
          const double f = hist[static_cast<std::size_t>(bin)] > 0
                               ? (counts[1] * k / dims_[a] - cumulative) / hist[static_cast<std::size_t>(bin)]
                               : 0.0;
          b[static_cast<std::size_t>(k)] = lo + extent * (bin + f) / kBins;
          ++k;
        }
        cumulative = next;
      }
      // Keep every box at least two ghost layers wide (and a little more, so the check passes).
      const double least = 2.0 * width * (1.0 + 1e-9);
      if (extent < least * dims_[a]) continue;
      for (int q = 1; q < dims_[a]; ++q)
        b[static_cast<std::size_t>(q)] = std::max(b[static_cast<std::size_t>(q)], b[static_cast<std::size_t>(q) - 1] + least);
      for (int q = dims_[a] - 1; q >= 1; --q)
        b[static_cast<std::size_t>(q)] = std::min(b[static_cast<std::size_t>(q)], b[static_cast<std::size_t>(q) + 1] - least);
      moved |= b != bounds_[a];
      bounds_[a] = std::move(b);
    }
    if (moved) ++rebalances_;

  }

  // Owned particles that are no longer in this box go to their owners, with their springs.
  void migrate(Particles& p, std::size_t& n_owned, CarriedHistory& h) {
    std::vector<std::vector<double>> out(static_cast<std::size_t>(size_));
    std::size_t kept = 0;
    CarriedHistory rest;
    for (std::size_t i = 0; i < n_owned; ++i) {
      const int to = owner(p.x[i], p.y[i], p.z[i]);
      const std::uint32_t b = h.begin[i], e = h.begin[i + 1];
      if (to == rank_) {
        p.copy_slot(i, kept++);
        for (std::uint32_t q = b; q < e; ++q) rest.keep(h.key[q], &h.xi[3 * std::size_t{q}], false);
        rest.end_row();
        continue;
      }
      std::vector<double>& o = out[static_cast<std::size_t>(to)];
      for_each_array(p, [&](AlignedVector<double>& a) { o.push_back(a[i]); });
      o.insert(o.end(), {double(p.id[i]), double(p.material[i]), double(e - b)});
      for (std::uint32_t q = b; q < e; ++q)
        o.insert(o.end(), {double(h.key[q]), h.xi[3 * std::size_t{q}], h.xi[3 * std::size_t{q} + 1], h.xi[3 * std::size_t{q} + 2]});
    }
    const std::vector<double> in = all_to_all(out, nullptr);
    p.truncate(kept);
    reserve_for(p, kept + in.size() / 21);  // at least 21 doubles a migrant
    for (std::size_t q = 0; q < in.size();) {
      int f = 0;
      for_each_array(p, [&](AlignedVector<double>& a) { a.push_back(in[q + static_cast<std::size_t>(f++)]); });
      q += kParticleArrays.size();
      p.id.push_back(static_cast<std::uint32_t>(in[q]));
      p.material.push_back(static_cast<std::int32_t>(in[q + 1]));
      const auto springs = static_cast<std::size_t>(in[q + 2]);
      q += 3;
      for (std::size_t k = 0; k < springs; ++k, q += 4) rest.keep(static_cast<std::uint32_t>(in[q]), &in[q + 1], false);
      rest.end_row();
    }
    n_owned = p.size();
    owned_now_ = n_owned;
    h = std::move(rest);
  }

  std::vector<double> share_near(std::span<const double> rows, std::size_t fields, double width) override {
    std::vector<Box> boxes(static_cast<std::size_t>(size_));
    for (int r = 0; r < size_; ++r) boxes[static_cast<std::size_t>(r)] = box_of(r);
    std::vector<std::vector<double>> out(static_cast<std::size_t>(size_));
    for (std::size_t q = 0; q + fields <= rows.size() && fields >= 3; q += fields) {
      const double* row = rows.data() + q;
      for (int r = 0; r < size_; ++r) {
        if (r == rank_) continue;
        const Box& b = boxes[static_cast<std::size_t>(r)];
        bool near = true;
        for (int a = 0; a < 3 && near; ++a) near = interval_gap(b.min[a], b.max[a], row[a], row[a], period_[a]) < width;
        if (near) out[static_cast<std::size_t>(r)].insert(out[static_cast<std::size_t>(r)].end(), row, row + fields);
      }
    }
    return all_to_all(out, nullptr);
  }

  // Copies of the owned particles within `width` of a neighbouring box go to it; the copies
  // of the others' particles are appended after the owned ones, by sending process.
  void fetch_ghosts(Particles& p, std::size_t n_owned, double width) {
    neighbors_.clear();
    std::vector<Box> boxes;
    const Box mine = box_of(rank_);
    for (int r = 0; r < size_; ++r) {
      if (r == rank_) continue;
      const Box b = box_of(r);
      bool near = true;
      for (int a = 0; a < 3; ++a) near &= interval_gap(mine.min[a], mine.max[a], b.min[a], b.max[a], period_[a]) < width;
      if (near) neighbors_.push_back(r), boxes.push_back(b);
    }
    send_index_.assign(neighbors_.size(), {});
    std::vector<std::vector<double>> out(static_cast<std::size_t>(size_));
    for (std::size_t i = 0; i < n_owned; ++i) {
      const double v[3] = {p.x[i], p.y[i], p.z[i]};
      for (std::size_t k = 0; k < neighbors_.size(); ++k) {
        bool near = true;
        for (int a = 0; a < 3 && near; ++a)
          near = interval_gap(boxes[k].min[a], boxes[k].max[a], v[a], v[a], period_[a]) < width;
        if (!near) continue;
        send_index_[k].push_back(static_cast<std::uint32_t>(i));
        std::vector<double>& o = out[static_cast<std::size_t>(neighbors_[k])];
        o.insert(o.end(), {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i],
                           p.radius[i], p.inv_mass[i], p.inv_inertia[i], double(p.id[i]), double(p.material[i])});
      }
    }
    std::vector<int> from_count;
    const std::vector<double> in = all_to_all(out, &from_count);
    recv_count_.assign(neighbors_.size(), 0);
    for (std::size_t k = 0; k < neighbors_.size(); ++k)
      recv_count_[k] = from_count[static_cast<std::size_t>(neighbors_[k])] / kGhostFields;
    ghost_slot_.clear();
    reserve_for(p, p.size() + in.size() / kGhostFields);
    for (std::size_t q = 0; q < in.size(); q += kGhostFields) {
      ghost_slot_.push_back(static_cast<std::uint32_t>(p.size()));
      const double* g = &in[q];
      p.x.push_back(g[0]), p.y.push_back(g[1]), p.z.push_back(g[2]);
      p.vx.push_back(g[3]), p.vy.push_back(g[4]), p.vz.push_back(g[5]);
      p.wx.push_back(g[6]), p.wy.push_back(g[7]), p.wz.push_back(g[8]);
      for (auto* f : {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz}) f->push_back(0.0);
      p.radius.push_back(g[9]), p.inv_mass.push_back(g[10]), p.inv_inertia.push_back(g[11]);
      p.id.push_back(static_cast<std::uint32_t>(g[12]));
      p.material.push_back(static_cast<std::int32_t>(g[13]));
    }
    std::size_t sent = 0;
    for (const auto& list : send_index_) sent += list.size();
    send_buffer_.resize(sent * kRefreshFields);
    recv_buffer_.resize(ghost_slot_.size() * kRefreshFields);
    requests_.reserve(2 * neighbors_.size());
  }

  // Every process's `out[r]` to process r; returns what arrived, by sending process
  // (`counts`: how many doubles from each).
  std::vector<double> all_to_all(const std::vector<std::vector<double>>& out, std::vector<int>* counts) const {
    const auto n = static_cast<std::size_t>(size_);
    std::vector<int> send_counts(n), recv_counts(n), send_displs(n), recv_displs(n);
    std::vector<double> flat;
    for (std::size_t r = 0; r < n; ++r) {
      send_displs[r] = static_cast<int>(flat.size());
      send_counts[r] = static_cast<int>(out[r].size());
      flat.insert(flat.end(), out[r].begin(), out[r].end());
    }
    MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    int total = 0;
    for (std::size_t r = 0; r < n; ++r) recv_displs[r] = total, total += recv_counts[r];
    std::vector<double> in(static_cast<std::size_t>(total));
    MPI_Alltoallv(flat.data(), send_counts.data(), send_displs.data(), MPI_DOUBLE, in.data(), recv_counts.data(),
                  recv_displs.data(), MPI_DOUBLE, MPI_COMM_WORLD);
    if (counts) *counts = std::move(recv_counts);
    return in;
  }

  Box domain_;
  std::array<bool, 3> periodic_;
  double period_[3]{};
  double threshold_;
  int rank_ = 0, size_ = 1;
  std::array<int, 3> dims_{1, 1, 1};
  std::array<std::vector<double>, 3> bounds_;  // dims + 1 boundaries per axis
  int rebalances_ = 0;
  std::size_t owned_now_ = 0;
  std::vector<int> neighbors_;                       // processes whose boxes are within a ghost layer
  std::vector<std::vector<std::uint32_t>> send_index_;  // per neighbour: owned slots it holds as ghosts
  std::vector<int> recv_count_;                      // per neighbour: ghosts it sends
  std::vector<std::uint32_t> ghost_slot_;            // slot of every ghost, in arrival order
  std::vector<std::uint32_t> inverse_;
  std::vector<double> send_buffer_, recv_buffer_;
  std::vector<MPI_Request> requests_;
};

}  // namespace

// When a process dies without a word (killed, out of memory), mpirun ends the others with
// SIGTERM while they wait for it in a message. Each then says, from the signal handler (so
// only async-signal-safe calls: kill, write), which process of its machine is gone, the step
// it had reached and the newest checkpoint.
namespace {
namespace lost {
constexpr int kMaxRanks = 4096;  // beyond, the lost process is not looked for
int rank = 0, count = 1;
pid_t pids[kMaxRanks];
bool same_host[kMaxRanks];
std::atomic<std::uint64_t> step{0};
char checkpoint[2][1024];  // written alternately; `current` says which is complete
std::atomic<int> current{-1};

// Appends text or a number to buf (at most end), async-signal-safe.
char* put(char* at, char* end, const char* text) {
  while (*text && at < end) *at++ = *text++;
  return at;
}
char* put(char* at, char* end, std::uint64_t v) {
  char digits[24];
  int n = 0;
  do digits[n++] = static_cast<char>('0' + v % 10), v /= 10;
  while (v > 0);
  while (n > 0 && at < end) *at++ = digits[--n];
  return at;
}

extern "C" void on_terminate(int) {
  char buf[2048];
  char* at = buf;
  char* const end = buf + sizeof buf - 1;
  at = put(at, end, "cascade: error (process ");
  at = put(at, end, static_cast<std::uint64_t>(rank));
  at = put(at, end, "): ended by mpirun at step ");
  at = put(at, end, step.load());
  bool named = false;
  for (int r = 0; r < count && r < kMaxRanks; ++r) {
    if (r == rank || !same_host[r] || ::kill(pids[r], 0) == 0 || errno != ESRCH) continue;
    at = put(at, end, named ? ", " : ": process ");
    at = put(at, end, static_cast<std::uint64_t>(r));
    named = true;
  }
  at = put(at, end, named ? " was lost (it ended without a message)" : ": another process was lost or the run was stopped");
  const int c = current.load();
  at = put(at, end, c >= 0 ? "; the newest checkpoint is " : "; no checkpoint was written yet");
  if (c >= 0) at = put(at, end, checkpoint[c]);
  *at++ = '\n';
  (void)!::write(2, buf, static_cast<std::size_t>(at - buf));
  ::_exit(1);
}

void install() {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &count);
  if (count < 2 || count > kMaxRanks) return;
  std::vector<int> all_pids(static_cast<std::size_t>(count));
  const int me = static_cast<int>(::getpid());
  MPI_Allgather(&me, 1, MPI_INT, all_pids.data(), 1, MPI_INT, MPI_COMM_WORLD);
  char host[MPI_MAX_PROCESSOR_NAME] = {};
  int len = 0;
  MPI_Get_processor_name(host, &len);
  std::vector<char> hosts(static_cast<std::size_t>(count) * MPI_MAX_PROCESSOR_NAME);
  MPI_Allgather(host, MPI_MAX_PROCESSOR_NAME, MPI_CHAR, hosts.data(), MPI_MAX_PROCESSOR_NAME, MPI_CHAR, MPI_COMM_WORLD);
  for (int r = 0; r < count; ++r) {
    pids[r] = static_cast<pid_t>(all_pids[static_cast<std::size_t>(r)]);
    same_host[r] = std::strncmp(host, &hosts[static_cast<std::size_t>(r) * MPI_MAX_PROCESSOR_NAME], MPI_MAX_PROCESSOR_NAME) == 0;
  }
  std::signal(SIGTERM, on_terminate);
}
}  // namespace lost

}  // namespace

void init_processes(int& argc, char**& argv) {
  // Only under mpirun: a plain `cascade run` must not need an MPI runtime that works.
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMI_SIZE") && !std::getenv("PMIX_RANK")) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  g_started = true;
  lost::install();
}

void note_progress(std::uint64_t step, const std::string& latest_checkpoint) {
  lost::step.store(step);
  if (latest_checkpoint.empty()) return;
  const int next = lost::current.load() == 0 ? 1 : 0;
  const std::size_t n = std::min(latest_checkpoint.size(), sizeof lost::checkpoint[0] - 1);
  std::memcpy(lost::checkpoint[next], latest_checkpoint.data(), n);
  lost::checkpoint[next][n] = '\0';
  lost::current.store(next);
}

void finalize_processes() {
  if (g_started) MPI_Finalize();
  g_started = false;
}

void abort_processes(int status) {
  if (g_started && process_count() > 1) MPI_Abort(MPI_COMM_WORLD, status);
}

int process_rank() {
  int r = 0;
  if (g_started) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int process_count() {
  int n = 1;
  if (g_started) MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

bool on_any_process(bool flag) {
  if (!g_started) return flag;
  int any = flag ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  return any != 0;
}

bool mpi_built() { return true; }

std::unique_ptr<Halo> make_halo(const DemSettings& settings, const DecompositionSettings& split) {
  if (process_count() == 1) return nullptr;
  return std::make_unique<MpiHalo>(settings, split);
}

DecompositionReport report(Halo& halo) {
  auto& h = dynamic_cast<MpiHalo&>(halo);
  return h.figures(h.owned_now());
}

}  // namespace cascade
