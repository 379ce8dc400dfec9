#pragma once
/// \file The plane wall every group shares: the sphere DEM, the mesh DEM's floors and the
/// particle models (SPH, spring-mass) all bound their particles with it.

#include <cstdint>
#include <string>

#include "cascade/core/math.hpp"

namespace cascade {

/// An infinite plane; particles live on the side the normal points to.
struct Wall {
  Vec3 point{};
  Vec3 normal{0, 0, 1};       ///< unit length
  int material = -1;          ///< index into the scene's materials (contact laws); -1: rigid
  std::string label;          ///< for messages and walls.vtp ("wall 2", "box 0 x-min")
};

/// A plane wall as plain numbers, for per-element bodies (host or device): a point, the unit
/// normal into the particles' side, and the column of a coefficient table its material picks
/// (the sphere DEM's; unused elsewhere).
struct PlaneWall {
  double point[3];
  double normal[3];
  std::int32_t column;
};

}  // namespace cascade
