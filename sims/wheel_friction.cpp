#include "wheel_friction.hpp"

#include <algorithm>
#include <cmath>

namespace compctl {
namespace {

// The impulse that brings momentum m * v to zero, clamped to [-limit, limit].
double clamped_stop(double mass, double v, double limit) { return std::clamp(-mass * v, -limit, limit); }

}  // namespace

Vec2 wheel_friction_impulse(const WheelFriction& friction, double mass, Vec2 velocity, double angle, double dt) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  // Components in the segment's frame: t along its axis (towards the head), n to its left.
  const double vt = c * velocity.x + s * velocity.y;
  const double vn = -s * velocity.x + c * velocity.y;
  const double weight_dt = mass * friction.gravity * dt;
  const double jt = clamped_stop(mass, vt, friction.tangential_coefficient * weight_dt);
  const double jn = clamped_stop(mass, vn, friction.normal_coefficient * weight_dt);
  return {c * jt - s * jn, s * jt + c * jn};
}

}  // namespace compctl
