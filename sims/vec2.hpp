#pragma once
/// Vec2: a point or vector of the plane in metres, in double precision. The simulations' observers return
/// it so that no user of sims/ sees a Box2D type.
namespace compctl {

/// x to the right, y up (looking down on the ground plane); angles are counter-clockwise from +x.
struct Vec2 {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const Vec2&, const Vec2&) = default;
};

}  // namespace compctl
