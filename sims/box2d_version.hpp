#pragma once
/// The Box2D version compctl was built against, written next to every simulation result.
#include <string>

namespace compctl {

/// "2.4.1".
std::string box2d_version();

}  // namespace compctl
