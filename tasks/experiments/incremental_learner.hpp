#pragma once
/// The incremental learner: tasks learnt one after another, each adding and training only a new sub-controller
/// and gating row, through any registered optimiser. Genotype layout and budgets: docs/compositional.md.
#include <compctl/core/evaluator.hpp>
#include <compctl/core/optimizer.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/task.hpp>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <compctl/tasks/controller_objective.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/sub_controller.hpp>

namespace compctl {

/// How each task is trained (all optional in JSON, "learner.<field>" in errors). The defaults are the
/// paper's and ours: threshold 0.9, 20000 epochs, genes starting in [-0.5, 0.5], unbounded.
struct LearnerSettings {
  std::string optimizer = "cma-es";                                ///< registry name
  nlohmann::json optimizer_parameters = nlohmann::json::object();  ///< its parameter overrides
  std::optional<double> threshold = 0.9;  ///< stop a task once its loss <= threshold (JSON null: never)
  std::uint64_t max_epochs = 20000;       ///< generations per task (0: no limit)
  /// Evaluations per task (0: no limit). Checked before each generation, as Budget::max_evaluations is: the
  /// last generation may overshoot by less than one population. A task needs some limit: max_epochs,
  /// max_evaluations or a threshold.
  std::uint64_t max_evaluations = 0;
  double init_lower = -0.5;  ///< initial region of the sub-controller's genes
  double init_upper = 0.5;
  double gating_init_lower = -0.5;  ///< initial region of the gating coefficients
  double gating_init_upper = 0.5;
  double lower = -std::numeric_limits<double>::infinity();  ///< hard bounds of the sub-controller's genes
  double upper = std::numeric_limits<double>::infinity();
  double gating_lower = -std::numeric_limits<double>::infinity();  ///< hard bounds of the gating coefficients
  double gating_upper = std::numeric_limits<double>::infinity();
  bool record_history = false;  ///< keep every generation's record in the task results

  /// Throws ConfigError ("<owner>.<field>"): regions finite and non-empty, inside the bounds; some limit set.
  void validate(const std::string& owner = "learner") const;
  /// Every field, infinities as "inf"/"-inf".
  nlohmann::json to_json() const;
  /// Throws ConfigError naming an unknown, ill-typed or invalid field.
  static LearnerSettings from_json(const nlohmann::json& overrides, const std::string& owner = "learner");
};

/// The search space of row `row` of a controller whose sub-controllers have `parameters` parameters: the
/// parameters, then the row + 1 gating coefficients (IncrementalTask's genotype), with settings' hard bounds
/// and initial regions.
SearchSpace row_search_space(Eigen::Index parameters, std::size_t row, const LearnerSettings& settings);

/// The optimisation problem of training one new row: a Task whose genotype is the new sub-controller's
/// parameters followed by the row's gating coefficients g_0..g_row. evaluate() is
/// objective.loss(decode(x), row, task); for an open-loop objective it is computed without building the
/// controller, from the frozen sub-controllers' outputs cached at construction, with the same bits.
class IncrementalTask final : public Task {
 public:
  /// Trains row k = frozen.task_count() for objective task `task`, with a new sub-controller shaped like
  /// prototype (its parameters are ignored). Copies what it needs. Throws ConfigError when the task index is
  /// out of range, the prototype does not fit the frozen controller, or the settings are invalid.
  IncrementalTask(const CompositionalController& frozen, const ControllerObjective& objective, std::size_t task,
                  const SubController& prototype, const LearnerSettings& settings);

  /// "incremental:<task name>".
  std::string name() const override;
  SearchSpace search_space() const override;
  /// Throws std::invalid_argument on a genotype of the wrong dimension, or what the objective throws.
  double evaluate(const Genotype& x, const EvalContext& context) const override;
  /// evaluate() of each, the new sub-controllers' responses computed together (SubController::respond_batch()).
  void evaluate_batch(std::span<const Genotype> candidates, const EvalContext& first,
                      std::span<double> fitness) const override;
  /// The prototype's batch size for an open-loop objective, else 1.
  std::size_t batch_size() const override;
  ThreadSafety thread_safety() const override { return objective_->thread_safety(); }
  std::unique_ptr<Task> clone() const override;
  /// {"name", "task", "row", "objective", "prototype", "tau", "learner", "frozen"}; task_from_description() rebuilds
  /// it for the snake objective (MPI workers do).
  nlohmann::json describe() const override;

  /// The controller genotype x stands for: the frozen rows plus row k (named after the task).
  CompositionalController decode(const Genotype& x) const;
  /// objective.loss(decode(x), row, task): the slow path, for tests and for objectives that are not open loop.
  double evaluate_by_decoding(const Genotype& x) const;

  std::size_t row() const { return row_; }
  std::size_t task() const { return task_; }
  Eigen::Index sub_parameter_count() const { return prototype_->parameter_count(); }

 private:
  std::shared_ptr<const CompositionalController> frozen_;
  std::shared_ptr<const ControllerObjective> objective_;
  std::shared_ptr<const SubController> prototype_;
  std::size_t task_;
  std::size_t row_;
  LearnerSettings settings_;
  // Open-loop objectives only: the frozen sub-controllers' responses to the task's inputs.
  std::shared_ptr<const std::vector<Eigen::MatrixXd>> frozen_outputs_;
};

/// What training one task gave.
struct TaskResult {
  std::size_t row = 0;   ///< its gating row and sub-controller in the controller
  std::size_t task = 0;  ///< its index in the objective
  std::string name;
  std::uint64_t seed = 0;    ///< optimiser seed and run seed
  std::uint64_t epochs = 0;  ///< generations used
  std::uint64_t evaluations = 0;
  double error = 0.0;  ///< loss of the genotype kept (the best one seen)
  bool reached_threshold = false;
  StopReason stop_reason = StopReason::none;
  Eigen::VectorXd gating_coefficients;  ///< g_0..g_k of the row
  Eigen::VectorXd gating_weights;       ///< w_0..w_k of the row
  Eigen::MatrixXd outputs;              ///< the row's response to the task's inputs (open-loop objectives; else empty)
  nlohmann::json optimizer;             ///< {"name", "parameters"} as resolved
  double seconds = 0.0;
  std::vector<GenerationRecord> history;  ///< when LearnerSettings::record_history

  /// with_timings = false leaves out wall times, for bit-for-bit comparisons.
  nlohmann::json to_json(bool with_timings = true) const;
  /// Inverse of to_json() (seconds 0 when absent). Throws StateError or a JSON error on malformed content.
  static TaskResult from_json(const nlohmann::json& j);
};

/// A task's training part-way, for checkpoints: the optimiser's whole state and the run loop's record so far.
/// learn_task() given it goes on where the interrupted call was and ends with the same result, bit for bit.
struct TaskProgress {
  std::size_t task = 0;            ///< the objective task under way
  nlohmann::json optimizer_state;  ///< Optimizer::save_state()
  RunResult run;                   ///< the run so far (RunOptions::resume)

  nlohmann::json to_json() const;
  /// Throws StateError or a JSON error on malformed content.
  static TaskProgress from_json(const nlohmann::json& j);
};

/// Called after every generation of every task; return false to stop (the current task keeps its best so
/// far, with StopReason::callback, and learn_tasks() trains no further task).
using LearnerCallback =
    std::function<bool(std::size_t row, std::size_t task, const GenerationRecord& record, const Optimizer& optimizer)>;
/// Called after every generation of every task with the run so far: with optimizer.save_state() it makes the
/// TaskProgress a checkpoint needs.
using LearnerStateCallback =
    std::function<void(std::size_t row, std::size_t task, const RunResult& so_far, const Optimizer& optimizer)>;

class IncrementalLearner {
 public:
  /// Throws ConfigError for invalid settings. The evaluator must outlive the learner.
  IncrementalLearner(LearnerSettings settings, Evaluator& evaluator);

  const LearnerSettings& settings() const { return settings_; }
  /// Adds a per-generation callback.
  void on_generation(LearnerCallback callback) { callbacks_.push_back(std::move(callback)); }
  /// Adds a per-generation state callback (for checkpoints).
  void on_state(LearnerStateCallback callback) { state_callbacks_.push_back(std::move(callback)); }

  /// Trains objective task `task` as a new row of controller (appended, named after the task) with a new
  /// sub-controller shaped like prototype; optimiser and run seeded with seed. Throws ConfigError (unknown
  /// optimiser, bad sizes), EvaluationError (the objective threw), std::runtime_error when no evaluation
  /// gave a finite loss.
  TaskResult learn_task(CompositionalController& controller, const ControllerObjective& objective, std::size_t task,
                        const SubController& prototype, std::uint64_t seed);
  /// learn_task() going on from progress, which an interrupted call with the same controller, objective, task,
  /// prototype, seed and settings reported: the same result and controller, bit for bit, as the uninterrupted
  /// call. Throws StateError when progress is of another task or its optimiser state does not fit.
  TaskResult learn_task(CompositionalController& controller, const ControllerObjective& objective, std::size_t task,
                        const SubController& prototype, std::uint64_t seed, const TaskProgress& progress);
  /// learn_task() for each of tasks in order, task j with seed task_seed(trial_seed, j); stops early when a
  /// callback stops a task.
  std::vector<TaskResult> learn_tasks(CompositionalController& controller, const ControllerObjective& objective,
                                      const std::vector<std::size_t>& tasks, const SubController& prototype,
                                      std::uint64_t trial_seed);
  /// Every task of the objective, in order.
  std::vector<TaskResult> learn_tasks(CompositionalController& controller, const ControllerObjective& objective,
                                      const SubController& prototype, std::uint64_t trial_seed);

  /// The seed of objective task j in a trial: a hash of (trial_seed, j), so that a task draws the same
  /// optimiser seed whether it is learnt from scratch or after others.
  static std::uint64_t task_seed(std::uint64_t trial_seed, std::size_t task);

 private:
  TaskResult learn(CompositionalController& controller, const ControllerObjective& objective, std::size_t task,
                   const SubController& prototype, std::uint64_t seed, const TaskProgress* progress);

  LearnerSettings settings_;
  Evaluator* evaluator_;
  std::vector<LearnerCallback> callbacks_;
  std::vector<LearnerStateCallback> state_callbacks_;
};

}  // namespace compctl
