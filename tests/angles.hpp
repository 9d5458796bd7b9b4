#pragma once
/// Angles in the tests: 30 * kDeg, kPi / 2.
#include <numbers>

namespace compctl::test {

inline constexpr double kPi = std::numbers::pi;           ///< pi
inline constexpr double kDeg = std::numbers::pi / 180.0;  ///< one degree in radians

}  // namespace compctl::test
