#pragma once
/// \file What the files of MeshSystem (mesh_system.cpp, mesh_contacts.cpp) share. Internal to src/dem.

#include <chrono>
#include <string>

#include "cascade/dem/mesh_system.hpp"

namespace cascade::mesh_detail {

inline std::string body_name(const RigidBodies& b, std::size_t i) { return "body " + std::to_string(b.id[i]); }

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace cascade::mesh_detail
