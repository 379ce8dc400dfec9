#pragma once
/// \file The CUDA backend as the rest of Cascade sees it (docs/gpu.md): whether this build has
/// one, what devices it sees, and the one clear error a run that asks for the GPU gets when it
/// cannot have it. The kernels' per-element bodies live with their layers (grid/grid_bodies.hpp)
/// and run on the host in every build; the launches (src/gpu/cuda/*.cu) exist only where CMake
/// found nvcc (CASCADE_CUDA).

#include <string>
#include <string_view>

namespace cascade::gpu {

/// The CUDA devices this process can use: 0 with `why` set when there is none (no CUDA backend
/// in this build, the runtime's error, or no device visible).
[[nodiscard]] int usable_devices(std::string& why);

/// One line for `cascade --version`: "gpu none (...why...)" or "gpu cuda: N device(s) (name, ...)".
[[nodiscard]] std::string description();

/// Why a run cannot step on the GPU here: no CUDA backend in this build, no CUDA device, or a
/// scene the backend does not step; empty if it can.
[[nodiscard]] std::string why_no_gpu_run();

/// Throws cascade::Error "WHERE: device = "gpu": REASON" unless the GPU can step the run.
void require_gpu_run(std::string_view where);

}  // namespace cascade::gpu
