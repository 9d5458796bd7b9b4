#include "format.hpp"

#include <cmath>
#include <cstdio>

namespace compctl {

std::string short_number(double x) {
  if (std::isnan(x)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", x);
  return buffer;
}

}  // namespace compctl
