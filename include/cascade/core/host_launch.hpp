#pragma once
/// \file The host's stand-in for a kernel launch: body(i) for every index, as the GPU runs one
/// thread per element. The gpu-host tests run the per-element bodies through it (any order is
/// allowed on the device; here, to show it, the indices run backwards).

#include <cstddef>

namespace cascade::gpu {

template <class Body>
void host_launch(std::size_t n, Body&& body) {
  for (std::size_t k = n; k-- > 0;) body(k);
}

}  // namespace cascade::gpu
