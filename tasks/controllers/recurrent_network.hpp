#pragma once
/// RecurrentNetwork: the paper's sub-controller (eq. 2), a fully connected recurrent network of tanh neurons
/// without biases. Equation, genotype layout and summation order: docs/compositional.md.
#include <nlohmann/json.hpp>
#include <string>

#include "sub_controller.hpp"

namespace compctl {

/// Sizes of a RecurrentNetwork (all optional in JSON: {"neurons": 7, "inputs": 1, "outputs": 1}).
struct RecurrentNetworkSettings {
  int neurons = 7;
  int inputs = 1;
  int outputs = 1;  ///< the first `outputs` neurons; 1 <= outputs <= neurons

  /// Throws ConfigError ("<owner>.neurons" etc.): neurons in [1, 4096], inputs in [0, 4096], outputs in [1, neurons].
  void validate(const std::string& owner = "rnn") const;
  /// Throws ConfigError on an unknown or ill-typed field, or invalid sizes.
  static RecurrentNetworkSettings from_json(const nlohmann::json& j, const std::string& owner = "rnn");
  nlohmann::json to_json() const;
  /// N*I + N*N.
  Eigen::Index parameter_count() const;
};

class RecurrentNetwork final : public SubController {
 public:
  /// Zero weights. Throws ConfigError for invalid settings.
  explicit RecurrentNetwork(RecurrentNetworkSettings settings = {});

  std::string kind() const override { return "rnn"; }
  nlohmann::json settings() const override { return settings_.to_json(); }
  Eigen::Index input_size() const override { return settings_.inputs; }
  Eigen::Index output_size() const override { return settings_.outputs; }
  Eigen::Index parameter_count() const override { return settings_.parameter_count(); }
  /// 2N: o(t-1) in the first N entries, working space in the rest.
  Eigen::Index state_size() const override { return 2 * Eigen::Index{settings_.neurons}; }
  void step(const Eigen::Ref<const Eigen::VectorXd>& parameters, Eigen::Ref<Eigen::VectorXd> state,
            const Eigen::Ref<const Eigen::VectorXd>& input, Eigen::Ref<Eigen::VectorXd> output) const override;
  void respond(const Eigen::Ref<const Eigen::VectorXd>& parameters, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
               Eigen::Ref<Eigen::MatrixXd> outputs, Eigen::Ref<Eigen::VectorXd> state) const override;
  /// Eight networks at a time when they have the paper's 7 neurons (detail/rnn_batch.hpp), else respond() each.
  void respond_batch(const double* const* parameters, std::size_t count,
                     const Eigen::Ref<const Eigen::MatrixXd>& inputs, double* const* outputs,
                     Eigen::Ref<Eigen::VectorXd> state) const override;
  std::size_t batch_size() const override;
  std::unique_ptr<SubController> clone() const override { return std::make_unique<RecurrentNetwork>(*this); }

  const RecurrentNetworkSettings& network_settings() const { return settings_; }
  /// Offsets into the genotype: input weights u row-major, then recurrent weights v row-major.
  Eigen::Index input_weight_index(Eigen::Index i, Eigen::Index k) const { return i * settings_.inputs + k; }
  Eigen::Index recurrent_weight_index(Eigen::Index i, Eigen::Index j) const {
    return Eigen::Index{settings_.neurons} * settings_.inputs + i * settings_.neurons + j;
  }

 private:
  /// Whether respond_batch() has a kernel for these settings on this machine.
  bool batch_kernel_applies() const;

  RecurrentNetworkSettings settings_;
};

}  // namespace compctl
