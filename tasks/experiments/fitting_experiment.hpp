#pragma once
/// Every setting of the function-fitting experiment (learner, network, samples, tau, basis and targets), read
/// from and written to JSON. Docs: docs/function-fitting.md.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/fitting_objective.hpp>
#include "incremental_learner.hpp"

namespace compctl {

/// Every setting of the experiment (all optional in JSON; errors name "fitting.<field>").
struct FittingExperiment {
  LearnerSettings learner;           ///< optimiser, threshold 0.9, 20000 epochs, region [-0.5, 0.5]
  RecurrentNetworkSettings network;  ///< 7 neurons, 1 input, 1 output: 56 parameters
  FittingSamples samples;  ///< JSON: "samples", or "reading" (a name of fitting_readings()); to_json() writes both
  double tau = 4.0;
  std::vector<std::string> basis = basis_names();
  std::vector<std::string> targets = target_names();
  bool scratch_basis = false;  ///< the scratch scenario also learns the basis functions, each on its own

  /// Throws ConfigError naming the field (the network must have 1 input).
  void validate() const;
  /// Every setting, and descriptive fields (epoch, task_seed), which from_json() accepts back.
  nlohmann::json to_json() const;
  /// Throws ConfigError ("fitting.<field>") on an unknown, ill-typed or invalid field.
  static FittingExperiment from_json(const nlohmann::json& j);
  /// The objective of both scenarios: basis then targets.
  FunctionFitting objective() const;
};

}  // namespace compctl
