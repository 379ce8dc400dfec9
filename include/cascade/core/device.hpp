#pragma once
/// \file Where a run's particles are stepped: `[simulation] device = "cpu" | "gpu"` and
/// `cascade run --device`. The CPU always; the GPU only through the CUDA backend
/// (gpu/gpu_backend.hpp, docs/gpu.md), which says why it cannot when it cannot.

#include <optional>
#include <string_view>

namespace cascade {

enum class Device { cpu, gpu };

/// "cpu" or "gpu"; anything else: nullopt (the caller names the key and the accepted values).
[[nodiscard]] inline std::optional<Device> parse_device(std::string_view name) {
  if (name == "cpu") return Device::cpu;
  if (name == "gpu") return Device::gpu;
  return std::nullopt;
}

[[nodiscard]] inline const char* device_name(Device d) { return d == Device::gpu ? "gpu" : "cpu"; }

}  // namespace cascade
