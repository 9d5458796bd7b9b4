#include "sub_controller.hpp"

#include <compctl/core/error.hpp>

namespace compctl {

void SubController::respond(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                            const Eigen::Ref<const Eigen::MatrixXd>& inputs, Eigen::Ref<Eigen::MatrixXd> outputs,
                            Eigen::Ref<Eigen::VectorXd> state) const {
  state.setZero();
  for (Eigen::Index t = 0; t < inputs.cols(); ++t) step(parameters, state, inputs.col(t), outputs.col(t));
}

void SubController::respond_batch(const double* const* parameters, std::size_t count,
                                  const Eigen::Ref<const Eigen::MatrixXd>& inputs, double* const* outputs,
                                  Eigen::Ref<Eigen::VectorXd> state) const {
  for (std::size_t c = 0; c < count; ++c) {
    Eigen::Map<Eigen::MatrixXd> out(outputs[c], output_size(), inputs.cols());
    respond(Eigen::Map<const Eigen::VectorXd>(parameters[c], parameter_count()), inputs, out, state);
  }
}

void SubController::set_parameters(const Eigen::VectorXd& p) {
  if (p.size() != parameter_count())
    throw ConfigError(kind() + ".parameters", std::to_string(p.size()) + " values",
                      "expected " + std::to_string(parameter_count()));
  parameters_ = p;
}

Eigen::MatrixXd SubController::response(const Eigen::MatrixXd& inputs) const {
  if (inputs.rows() != input_size())
    throw ConfigError(kind() + ".inputs", std::to_string(inputs.rows()) + " rows",
                      "expected " + std::to_string(input_size()) + " input signals");
  Eigen::MatrixXd outputs(output_size(), inputs.cols());
  Eigen::VectorXd state(state_size());
  respond(parameters_, inputs, outputs, state);
  return outputs;
}

}  // namespace compctl
