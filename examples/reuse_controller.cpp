// User story: "Read a trained repertoire back and use it: run any of its tasks."
#include <cmath>
#include <cstdio>
#include <numbers>

#include <compctl/tasks/controllers/compositional_controller.hpp>

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : "rhythms_controller.json";
  const compctl::CompositionalController controller = compctl::CompositionalController::load(path);
  std::printf("%s: %zu tasks, tau %.1f\n", path.c_str(), controller.task_count(), controller.tau());

  Eigen::MatrixXd inputs(1, 100);
  for (int t = 0; t < 100; ++t) inputs(0, t) = std::sin(t * 2.0 * std::numbers::pi / 50.0);

  // Drive every task with the input it was trained on, one step at a time, as a robot loop would.
  int mismatches = 0;
  for (std::size_t k = 0; k < controller.task_count(); ++k) {
    compctl::CompositionalController::StepState state = controller.start(k);
    const Eigen::MatrixXd batch = controller.response(k, inputs);  // the whole sequence at once
    Eigen::VectorXd output(1);
    std::printf("%-8s", controller.task_name(k).c_str());
    for (int t = 0; t < 100; ++t) {
      controller.step(state, inputs.col(t), output);
      if (t % 10 == 0) std::printf(" %+.2f", output[0]);
      mismatches += output[0] != batch(0, t);
    }
    std::printf("\n");
  }
  if (mismatches) std::printf("step-wise and batch outputs differ at %d steps\n", mismatches);
  return mismatches == 0 ? 0 : 1;
}
