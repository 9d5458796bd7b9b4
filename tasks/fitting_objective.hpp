#pragma once
/// Function fitting's objective, the paper's first experiment: the target functions of Table 1, where they are
/// sampled, and the loss of a controller's outputs against them. Docs: docs/function-fitting.md.
#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "controller_objective.hpp"

namespace compctl {

/// One target function.
struct FittingTarget {
  std::string name;     ///< "B1"
  std::string formula;  ///< "sin x"
  double (*f)(double);
};

/// B1, B2, B3, T1, T2, T3, T4 (Table 1, in order), then T2-cubed-argument.
const std::vector<FittingTarget>& fitting_targets();
/// Throws ConfigError ("target") naming an unknown target.
const FittingTarget& fitting_target(const std::string& name);
/// {"B1", "B2", "B3"} and {"T1", "T2", "T3", "T4"}.
std::vector<std::string> basis_names();
std::vector<std::string> target_names();

/// Where the functions are sampled (all optional in JSON).
struct FittingSamples {
  int steps = 100;  ///< T
  int period = 50;  ///< steps per period of the cosine: x_t = t * 2 pi / period
  /// Throws ConfigError ("samples.steps", "samples.period"): both in [1, 1000000].
  void validate() const;
  /// The settings plus descriptive fields (phase, input and loss formulas), which from_json() accepts back.
  nlohmann::json to_json() const;
  /// Throws ConfigError ("samples.<field>") on an unknown, ill-typed or invalid field.
  static FittingSamples from_json(const nlohmann::json& j);
};

/// The fitting objective: task j is target targets[j]; inputs 1 x T (the cosine, the same for every task);
/// output_loss = sum_t (out_t - f(x_t))^2 over the first output row, summed in t order.
class FunctionFitting final : public OpenLoopObjective {
 public:
  /// Throws ConfigError for an unknown target name, an empty list or invalid samples.
  explicit FunctionFitting(std::vector<std::string> targets, FittingSamples samples = {});

  std::size_t task_count() const override { return targets_.size(); }
  std::string task_name(std::size_t task) const override;
  std::unique_ptr<ControllerObjective> clone() const override { return std::make_unique<FunctionFitting>(*this); }
  /// {"name": "function-fitting", "targets": [...], "samples": {...}, "formulas": [...], "loss": ...}
  nlohmann::json describe() const override;
  const Eigen::MatrixXd& inputs(std::size_t) const override { return inputs_; }
  /// Throws ConfigError when outputs is not 1 x steps (or wider) or task is out of range.
  double output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const override;

  const Eigen::VectorXd& phases() const { return phases_; }
  /// f(x_t) of a task. Throws ConfigError when out of range.
  const Eigen::VectorXd& target(std::size_t task) const;
  const FittingSamples& samples() const { return samples_; }

 private:
  std::vector<std::string> targets_;
  FittingSamples samples_;
  Eigen::VectorXd phases_;
  Eigen::MatrixXd inputs_;
  std::vector<Eigen::VectorXd> values_;
};

}  // namespace compctl
