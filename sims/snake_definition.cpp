#include "snake_definition.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace compctl {
namespace {

// sims depends on nothing of ours, so it cannot use core's value_text(); the same 17 significant digits.
void require(bool ok, const char* field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream text;
  text.precision(17);
  text << value;
  throw SnakeDefinitionError(std::string("snake.") + field, text.str(), rule);
}

void require_positive(const char* field, double value) {
  require(std::isfinite(value) && value > 0.0, field, value, "must be finite and > 0");
}

void require_non_negative(const char* field, double value) {
  require(std::isfinite(value) && value >= 0.0, field, value, "must be finite and >= 0");
}

}  // namespace

SnakeDefinitionError::SnakeDefinitionError(std::string field, std::string value, const std::string& rule)
    : std::invalid_argument("'" + field + "' = " + value + ": " + rule),
      field_(std::move(field)),
      value_(std::move(value)),
      rule_(rule) {}

void SnakeDefinition::validate() const {
  require(segment_count >= 2 && segment_count <= 64, "segment_count", segment_count, "must be between 2 and 64");
  require_positive("segment_length", segment_length);
  require_positive("segment_width", segment_width);
  require_positive("segment_mass", segment_mass);
  require(std::isfinite(joint_limit) && joint_limit > 0.0 && joint_limit < std::numbers::pi, "joint_limit", joint_limit,
          "must be in (0, pi) radians");
  require_non_negative("servo_gain", servo_gain);
  require_non_negative("max_motor_torque", max_motor_torque);
  require_non_negative("normal_friction", normal_friction);
  require_non_negative("tangential_friction", tangential_friction);
  require_non_negative("gravity", gravity);
  require_positive("control_step", control_step);
  require(substeps >= 1 && substeps <= 10000, "substeps", substeps, "must be between 1 and 10000");
  require(velocity_iterations >= 1 && velocity_iterations <= 1000, "velocity_iterations", velocity_iterations,
          "must be between 1 and 1000");
  require(position_iterations >= 1 && position_iterations <= 1000, "position_iterations", position_iterations,
          "must be between 1 and 1000");
  require(std::isfinite(initial_x), "initial_x", initial_x, "must be finite");
  require(std::isfinite(initial_y), "initial_y", initial_y, "must be finite");
  require(std::isfinite(initial_heading), "initial_heading", initial_heading, "must be finite");
}

}  // namespace compctl
