#pragma once
/// \file Where FireSystem::advance() runs its steps' bodies (models/fire_bodies.hpp) when not in
/// the CPU's own loops: a device (src/gpu/cuda/device_fire.cu) holding its own copy of the
/// particles, which grows as they are born. The system uploads at the start of each call and
/// downloads before an error and at the return; the births are drawn on the host (the emitters'
/// random streams) and appended to the backend's particles.

#include <cstddef>
#include <cstdint>

#include "cascade/grid/grid_bodies.hpp"
#include "cascade/models/fire_bodies.hpp"

namespace cascade::models {

class FireBackend {
 public:
  virtual ~FireBackend() = default;
  [[nodiscard]] virtual const char* name() const = 0;
  /// Copies the view's particles (and the air's modes) to the backend's arrays.
  virtual void upload(const FireView& view) = 0;
  /// Copies the backend's particles into the view's arrays (view.n of them: size() first).
  virtual void download(const FireView& view) = 0;
  /// The particles the backend holds now.
  [[nodiscard]] virtual std::uint32_t size() const = 0;
  /// fire_move on every particle with the step's constants (the view's numbers; its arrays are
  /// the host's and unused), then fire_fate: the first slot that is not finite (nothing else
  /// changes then), or, where every particle is, the count before the step (and the living ones
  /// are kept in their order).
  virtual std::size_t move(const FireView& step) = 0;
  /// Appends `born.n` particles (the view's arrays, on the host) after the backend's.
  virtual void append(const FireView& born) = 0;
  /// The bounding box of the finite coordinates (bounding_box of uniform_grid.hpp: 0 and 1 on an
  /// axis with none). C++17 for nvcc: no Box here.
  virtual void bounds(double lo[3], double hi[3]) = 0;
  /// Every array sorted stably by grid/grid_bodies.hpp's cell_key in `layout` (GridSorter's order).
  virtual void sort(const gpu::GridLayout& layout) = 0;
};

}  // namespace cascade::models
