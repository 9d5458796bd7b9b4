#include "controller_objective.hpp"

namespace compctl {

double OpenLoopObjective::loss(const CompositionalController& controller, std::size_t row, std::size_t task) const {
  const Eigen::MatrixXd& in = inputs(task);
  Eigen::MatrixXd out(controller.output_size(), in.cols());
  controller.respond(row, in, out);
  return output_loss(task, out);
}

}  // namespace compctl
