#include "cascade/models/sorted_neighbors.hpp"

#include <string>

#include "cascade/core/checked.hpp"
#include "cascade/core/error.hpp"

namespace cascade::models {

void SortedNeighbors::configure(double cutoff, double skin, const ModelDomain& domain) {
  cutoff_ = cutoff;
  skin_ = skin;
  spec_ = model_grid_spec(cutoff + skin, domain);
  for (int a = 0; a < 3; ++a) period_[a] = domain.periodic[a] ? domain.box.max[a] - domain.box.min[a] : 0.0;
  built_ = false;
}

bool SortedNeighbors::update(ParticleSet& p, std::initializer_list<AlignedVector<double>*> extra) {
  if (built_ && !list_.moved(p.x.data(), p.y.data(), p.z.data(), 0.5 * skin_, period_)) return false;
  rebuild(p, extra);
  return true;
}

void SortedNeighbors::rebuild(ParticleSet& p, std::initializer_list<AlignedVector<double>*> extra) {
  sorter_.sort(p, grid_, spec_, extra);
  list_.build(grid_, cutoff_ + skin_);
  built_ = true;
  ++rebuilds_;
}

void SortedNeighbors::adopt(std::span<const double> x0, std::span<const double> y0, std::span<const double> z0,
                            std::uint64_t builds) {
  grid_.build(x0, y0, z0, spec_);
  for (std::size_t i = 0; i < x0.size(); ++i)
    if (grid_.original_index(static_cast<std::uint32_t>(i)) != i)
      throw Error("internal: the step backend's particles are not in the grid order of its last build");
  list_.build(grid_, cutoff_ + skin_);
  built_ = true;
  rebuilds_ += builds;
}

ModelState SortedNeighbors::state(const ParticleSet& p, std::uint64_t step, double time) const {
  ModelState st{p, step, time, {}, {}, {}};
  for (int a = 0; a < 3; ++a) {
    const auto r = list_.reference(a);
    (a == 0 ? st.x0 : a == 1 ? st.y0 : st.z0).assign(r.begin(), r.end());
  }
  return st;
}

void SortedNeighbors::restore(ModelState& st, ParticleSet& p, std::uint64_t& step, double& time) {
  const std::size_t n = st.particles.size();
  if (n != p.size())
    throw Error("the checkpoint holds " + std::to_string(n) + " particles, the scene " + std::to_string(p.size()));
  if (st.x0.size() != n || st.y0.size() != n || st.z0.size() != n)
    throw Error("the checkpoint lacks the positions of the last neighbour-list build");
  st.particles.check_finite("checkpoint");
  if (!all_finite(st.x0) || !all_finite(st.y0) || !all_finite(st.z0) || !std::isfinite(st.time) || st.time < 0)
    throw Error("checkpoint: a reference position or the time is not a finite number");
  // Positions in grid order sort onto themselves (the counting sort is stable).
  grid_.build(st.x0, st.y0, st.z0, spec_);
  for (std::size_t i = 0; i < n; ++i)
    if (grid_.original_index(static_cast<std::uint32_t>(i)) != i)
      throw Error("corrupt checkpoint: the particles are not in the grid order of the last build");
  list_.build(grid_, cutoff_ + skin_);
  built_ = true;
  p = std::move(st.particles);
  step = st.step;
  time = st.time;
}

std::size_t SortedNeighbors::memory_bytes() const {
  return sorter_.memory_bytes() + grid_.memory_bytes() + list_.memory_bytes();
}

}  // namespace cascade::models
