#pragma once
/// The two single-RNN baselines of about the compositional controller's size (sequential fine-tuning and a
/// task-selector input) and the forgetting table. Parameter budgets: docs/function-fitting.md.
#include <compctl/core/evaluator.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <compctl/tasks/controller_objective.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include "incremental_learner.hpp"

namespace compctl {

/// Parameters of a compositional controller of `tasks` sub-controllers of `sub_parameters` each, with its
/// gating coefficients: tasks * sub_parameters + tasks (tasks + 1) / 2.
Eigen::Index compositional_parameter_count(Eigen::Index sub_parameters, std::size_t tasks);

/// Settings of both baselines (all optional in JSON; errors name "baselines.<field>").
struct MonolithicSettings {
  /// Optimiser, threshold and epochs per task, initial region and bounds of the weights (its gating fields
  /// are unused).
  LearnerSettings learner;
  int sequential_neurons = 20;         ///< 20 + 400 = 420 parameters
  int selector_neurons = 17;           ///< 17 * (1 + 7) + 289 = 425 parameters with 7 tasks
  double finetune_radius = 0.1;        ///< half-width of the start box around the previous task's weights
  std::uint64_t joint_max_epochs = 0;  ///< selector epochs; 0: learner.max_epochs times the number of tasks

  /// Throws ConfigError naming the field.
  void validate() const;
  nlohmann::json to_json() const;
  /// Throws ConfigError ("baselines.<field>") on an unknown, ill-typed or invalid field.
  static MonolithicSettings from_json(const nlohmann::json& j);
};

/// What the sequential baseline gave.
struct SequentialBaselineResult {
  RecurrentNetworkSettings network;
  Eigen::Index parameter_count = 0;
  std::vector<TaskResult> tasks;  ///< per task, at the end of its own training (no gating fields)
  Eigen::MatrixXd errors;         ///< errors(i, j): error on task j after training task i (forgetting matrix)
  Eigen::VectorXd weights;        ///< after the last task
  nlohmann::json to_json(bool with_timings = true) const;
};

/// What the selector baseline gave.
struct SelectorBaselineResult {
  RecurrentNetworkSettings network;
  Eigen::Index parameter_count = 0;
  TaskResult training;                   ///< the one joint run (its error is the sum over tasks; task = task_count())
  Eigen::VectorXd errors;                ///< per task, after training
  bool reached_threshold = false;        ///< every task's error <= threshold
  std::vector<Eigen::MatrixXd> outputs;  ///< per task
  Eigen::VectorXd weights;
  nlohmann::json to_json(bool with_timings = true) const;
};

/// Task j's selector input: objective.inputs(j) with task_count() rows appended, row j ones, others zeros.
Eigen::MatrixXd selector_inputs(const OpenLoopObjective& objective, std::size_t task);

/// Trains the sequential baseline on every task of the objective in order, task j seeded with
/// IncrementalLearner::task_seed(seed, j) (as the compositional learner seeds it). The callback sees
/// row 0 and task j. Throws ConfigError for bad settings or an unknown optimiser, EvaluationError when the
/// objective throws.
SequentialBaselineResult train_sequential_baseline(const OpenLoopObjective& objective,
                                                   const MonolithicSettings& settings, Evaluator& evaluator,
                                                   std::uint64_t seed, const LearnerCallback& callback = {});
/// Trains the selector baseline on all tasks together (its own seed, derived from seed). The callback sees
/// row 0 and task = task_count().
SelectorBaselineResult train_selector_baseline(const OpenLoopObjective& objective, const MonolithicSettings& settings,
                                               Evaluator& evaluator, std::uint64_t seed,
                                               const LearnerCallback& callback = {});

/// Errors per task and method, after all training: "does it forget?".
struct ForgettingTable {
  struct Row {
    std::string method;  ///< "compositional", "sequential", "selector"
    Eigen::Index parameters = 0;
    Eigen::VectorXd when_learnt;  ///< error on each task at the end of its own training (selector: joint)
    Eigen::VectorXd after_all;    ///< error on each task after the last task was trained
  };
  std::vector<std::string> tasks;
  std::vector<Row> rows;
  nlohmann::json to_json() const;
};

/// The table for a compositional controller trained on every task of the objective (compositional[k] the
/// result of task k, its row in controller) and the two baselines. Throws ConfigError when the sizes do not
/// match the objective.
ForgettingTable forgetting_table(const OpenLoopObjective& objective, const CompositionalController& controller,
                                 const std::vector<TaskResult>& compositional,
                                 const SequentialBaselineResult& sequential, const SelectorBaselineResult& selector);

}  // namespace compctl
