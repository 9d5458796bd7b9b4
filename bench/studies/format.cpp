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

std::string data_number(double x) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.10g", x);
  return buffer;
}

std::string fixed_number(double x, int decimals) {
  if (std::isnan(x)) return "-";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, x);
  return buffer;
}

std::string report_number(double x) {
  if (std::isnan(x)) return "-";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, std::fabs(x) >= 100.0 ? "%.0f" : "%.3g", x);
  return buffer;
}

}  // namespace compctl
