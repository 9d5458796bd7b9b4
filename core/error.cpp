#include "error.hpp"

#include <sstream>

namespace compctl {

std::string value_text(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

ConfigError::ConfigError(std::string field, std::string value, const std::string& why)
    : std::invalid_argument("'" + field + "' = " + value + ": " + why), field_(std::move(field)),
      value_(std::move(value)) {}

EvaluationError::EvaluationError(std::size_t index, const std::string& original_message)
    : std::runtime_error("evaluation of candidate " + std::to_string(index) + " failed: " + original_message),
      index_(index),
      original_(original_message) {}

}  // namespace compctl
