#pragma once
/// \file A wall's prescribed rigid motion: it translates with `velocity` and turns with
/// `angular_velocity` about the axis through `axis_point` (which travels with the wall), and its
/// surface may have a velocity of its own in its plane that moves no triangle (a conveyor belt).
/// A schedule makes velocity and angular velocity piecewise linear in time (a drum spun up, a
/// gate pulled). Walls feel no force: the motion is imposed whatever the particles do, and the
/// force and torque they exert on it are reported (docs/world.md).

#include <string>
#include <vector>

#include "cascade/core/math.hpp"

namespace cascade {

/// The wall's velocity and angular velocity at one time.
struct Twist {
  Vec3 velocity{};
  Vec3 angular_velocity{};
};

/// One key of a schedule: from here to the next key, velocity and angular velocity change linearly.
struct MotionKey {
  double time = 0;
  Vec3 velocity{};
  Vec3 angular_velocity{};
};

struct WallMotion {
  Vec3 velocity{};          ///< [m/s], of the wall and its axis point
  Vec3 angular_velocity{};  ///< [rad/s], about the axis through axis_point
  Vec3 axis_point{};        ///< a point of the rotation axis at time 0 [m]
  /// The surface's own velocity [m/s]: contacts feel its part in the triangle's plane; no
  /// triangle moves (a belt running over fixed rollers).
  Vec3 surface_velocity{};
  /// Keys in ascending time; when present, they give velocity and angular velocity (held
  /// before the first key and after the last) and the two fields above are unused.
  std::vector<MotionKey> schedule;

  /// Velocity and angular velocity at time t.
  [[nodiscard]] Twist at(double t) const;
  /// Whether the wall ever turns (some angular velocity not zero).
  [[nodiscard]] bool turns() const;
  /// Whether velocity and angular velocity change in time.
  [[nodiscard]] bool scheduled() const { return !schedule.empty(); }
};

/// cascade::Error, naming `who`, for a non-finite value or keys not in strictly ascending time.
void validate(const WallMotion& m, const std::string& who);

/// The rotation by angular velocity w over time h as a unit quaternion (w, x, y, z).
[[nodiscard]] Quat rotation_over(const Vec3& w, double h);

}  // namespace cascade
