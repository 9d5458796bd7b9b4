#pragma once
/// Angles in the snake tests, written in degrees: 30 * kDeg.
#include <numbers>

namespace compctl::test {

inline constexpr double kDeg = std::numbers::pi / 180.0;  ///< one degree in radians

}  // namespace compctl::test
