#include "cascade/dem/wall_motion.hpp"

#include <cmath>

#include "cascade/core/error.hpp"

namespace cascade {

namespace {

Vec3 lerp(const Vec3& a, const Vec3& b, double s) {
  return {a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])};
}

bool finite(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

bool zero(const Vec3& v) { return v[0] == 0 && v[1] == 0 && v[2] == 0; }

}  // namespace

Twist WallMotion::at(double t) const {
  if (schedule.empty()) return {velocity, angular_velocity};
  if (!(t > schedule.front().time)) return {schedule.front().velocity, schedule.front().angular_velocity};
  if (t >= schedule.back().time) return {schedule.back().velocity, schedule.back().angular_velocity};
  std::size_t k = 1;
  while (schedule[k].time <= t) ++k;  // schedule[k - 1].time <= t < schedule[k].time
  const MotionKey& a = schedule[k - 1];
  const MotionKey& b = schedule[k];
  const double s = (t - a.time) / (b.time - a.time);
  return {lerp(a.velocity, b.velocity, s), lerp(a.angular_velocity, b.angular_velocity, s)};
}

bool WallMotion::turns() const {
  if (schedule.empty()) return !zero(angular_velocity);
  for (const MotionKey& k : schedule)
    if (!zero(k.angular_velocity)) return true;
  return false;
}

void validate(const WallMotion& m, const std::string& who) {
  if (!finite(m.velocity) || !finite(m.angular_velocity) || !finite(m.axis_point) || !finite(m.surface_velocity))
    throw Error(who + ": velocity, angular_velocity, axis_point and surface_velocity must be finite numbers");
  for (std::size_t k = 0; k < m.schedule.size(); ++k) {
    const MotionKey& key = m.schedule[k];
    if (!std::isfinite(key.time) || !finite(key.velocity) || !finite(key.angular_velocity))
      throw Error(who + ": motion key " + std::to_string(k + 1) + " has a value that is not a finite number");
    if (k > 0 && !(key.time > m.schedule[k - 1].time))
      throw Error(who + ": motion key " + std::to_string(k + 1) + " is at time " + std::to_string(key.time) +
                  ", not after the key before it (" + std::to_string(m.schedule[k - 1].time) + ")");
  }
}

Quat rotation_over(const Vec3& w, double h) {
  const double rate = std::sqrt(dot(w, w));
  if (!(rate > 0)) return {1, 0, 0, 0};
  const double half = 0.5 * rate * h, s = std::sin(half) / rate;
  return {std::cos(half), s * w[0], s * w[1], s * w[2]};
}

}  // namespace cascade
