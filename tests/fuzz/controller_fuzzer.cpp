// Fuzz target: the controller files (CompositionalController::from_json, as `compctl snake --play` and the
// task families read them, with the snake settings compctl snake stores beside the controller). A controller
// that is accepted must answer one step of every task and survive its own round trip.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <compctl/core/json.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/snake_locomotion.hpp>
#include <compctl/tasks/snake_locomotion_settings.hpp>

#include "fuzz_support.hpp"

namespace {

void read(const std::string& text) {
  const nlohmann::json file = compctl::parse_json(text, "file", "'fuzz input'");
  const compctl::CompositionalController controller = compctl::CompositionalController::from_json(file);
  const nlohmann::json written = controller.to_json();
  if (compctl::CompositionalController::from_json(written).to_json() != written) {
    std::fprintf(stderr, "fuzz: a controller read back differs from the one written\n");
    std::abort();
  }
  for (std::size_t k = 0; k < controller.task_count() && k < 16; ++k) {
    compctl::CompositionalController::StepState state = controller.start(k);
    Eigen::VectorXd output(controller.output_size());
    controller.step(state, Eigen::VectorXd::Zero(controller.input_size()), output);
  }
  if (file.contains("snake_locomotion")) {
    const compctl::SnakeLocomotion objective(compctl::SnakeLocomotionSettings::from_json(file["snake_locomotion"]));
    objective.check_controller(controller);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  compctl::fuzz::expect_clean_refusal([&] { read(text); });
  return 0;
}
