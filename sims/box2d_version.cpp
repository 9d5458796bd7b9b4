#include "box2d_version.hpp"

#include <box2d/box2d.h>

namespace compctl {

std::string box2d_version() {
  return std::to_string(b2_version.major) + "." + std::to_string(b2_version.minor) + "." +
         std::to_string(b2_version.revision);
}

}  // namespace compctl
