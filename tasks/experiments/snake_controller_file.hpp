#pragma once
/// The controller file compctl snake writes: the controller with the settings of the snake it was trained on.
#include <nlohmann/json.hpp>

#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/snake_locomotion_settings.hpp>

namespace compctl {

/// The file compctl snake writes: controller.to_json() plus "snake_locomotion": the settings, so that a
/// replay runs the same snake. CompositionalController::from_json() reads it (it ignores the extra member).
nlohmann::json snake_controller_json(const CompositionalController& controller,
                                     const SnakeLocomotionSettings& settings);

}  // namespace compctl
