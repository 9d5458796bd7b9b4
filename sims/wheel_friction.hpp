#pragma once
/// Wheel friction: the ground's impulse on one snake segment with passive wheels, per physics substep, free of
/// Box2D so that it can be read and tested alone. The friction model: docs/snake.md.
#include "vec2.hpp"

namespace compctl {

/// The ground as the wheels feel it.
struct WheelFriction {
  double normal_coefficient = 1.0;      ///< mu_n, across the segment
  double tangential_coefficient = 0.1;  ///< mu_t, along the segment
  double gravity = 9.81;                ///< m/s^2
};

/// The impulse (N s, world frame) on a segment of the given mass (kg) moving at velocity (m/s, world frame)
/// with its long axis at angle (rad) during a substep of dt seconds. Inputs are trusted (the simulation
/// validated them); no throw.
Vec2 wheel_friction_impulse(const WheelFriction& friction, double mass, Vec2 velocity, double angle, double dt);

}  // namespace compctl
