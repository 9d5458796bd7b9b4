#include "snake_controller_file.hpp"

namespace compctl {

nlohmann::json snake_controller_json(const CompositionalController& controller,
                                     const SnakeLocomotionSettings& settings) {
  nlohmann::json j = controller.to_json();
  j["snake_locomotion"] = settings.to_json();
  return j;
}

}  // namespace compctl
