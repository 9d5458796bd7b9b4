#include "fitting_reading.hpp"

#include <compctl/core/error.hpp>

namespace compctl {

const std::vector<FittingReading>& fitting_readings() {
  static const std::vector<FittingReading> all = {
      {"strict", {.steps = 100, .period = 50}, "100 samples over two periods of 50"},
      {"coarse", {.steps = 20, .period = 10}, "20 samples over two periods of 10"},
      {"control-rate", {.steps = 20, .period = 20}, "20 samples over one period"},
  };
  return all;
}

FittingSamples fitting_reading(const std::string& name, const std::string& field) {
  std::string known;
  for (const auto& reading : fitting_readings()) {
    if (reading.name == name) return reading.samples;
    known += (known.empty() ? "" : ", ") + reading.name;
  }
  throw ConfigError(field, "'" + name + "'", "unknown; choose one of " + known);
}

std::optional<std::string> reading_name(const FittingSamples& samples) {
  for (const auto& reading : fitting_readings())
    if (reading.samples.steps == samples.steps && reading.samples.period == samples.period) return reading.name;
  return std::nullopt;
}

}  // namespace compctl
