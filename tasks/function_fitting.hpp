#pragma once
/// Function fitting, the paper's first experiment: a compositional controller of recurrent sub-controllers, fed a
/// cosine, learns the periodic functions of Table 1. Targets, samples and scenarios: docs/function-fitting.md.
#include <compctl/core/evaluator.hpp>
#include <compctl/core/task.hpp>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "compositional_controller.hpp"
#include "controller_objective.hpp"
#include "incremental_learner.hpp"
#include "recurrent_network.hpp"
#include "registry.hpp"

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

/// Every setting of the experiment (all optional in JSON; errors name "fitting.<field>").
struct FittingExperiment {
  LearnerSettings learner;           ///< optimiser, threshold 0.9, 20000 epochs, region [-0.5, 0.5]
  RecurrentNetworkSettings network;  ///< 7 neurons, 1 input, 1 output: 56 parameters
  FittingSamples samples;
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

/// What one trial of a scenario gave.
struct ScenarioResult {
  std::string scenario;  ///< "scratch" or "pretrained"
  std::uint64_t seed = 0;
  std::vector<TaskResult> tasks;  ///< scratch: one per target; pretrained: basis then targets, in order
  std::vector<CompositionalController> controllers;  ///< scratch: one per target; pretrained: one, all rows
  /// {"scenario", "seed", "tasks": [...], "controllers": [...]}.
  nlohmann::json to_json(bool with_timings = true) const;
  /// Inverse of to_json(). Throws StateError or a JSON error on malformed content.
  static ScenarioResult from_json(const nlohmann::json& j);
};

/// A trial of a scenario part-way, for checkpoints: the tasks finished so far and the one under way. fit_trial()
/// given it goes on exactly where the trial was.
struct TrialState {
  /// The scenario, the seed and the finished tasks; controllers: scratch, one per finished task; pretrained, the
  /// one controller with the finished rows (none before the first task ends).
  ScenarioResult done;
  std::optional<TaskProgress> current;  ///< the task under way, when it has begun
  bool finished = false;                ///< every task done: done is the trial's result

  nlohmann::json to_json() const;
  /// Throws StateError or a JSON error on malformed content.
  static TrialState from_json(const nlohmann::json& j);
};

/// How one trial is watched, saved and resumed (all optional).
struct TrialOptions {
  LearnerCallback callback;            ///< after every generation, as for fit_scratch()
  const TrialState* resume = nullptr;  ///< go on from this state (of the same scenario, seed and experiment)
  std::uint64_t save_every = 0;        ///< also save every this many generations of a task (0: only after tasks)
  std::function<void(const TrialState&)> save;  ///< called after every finished task (and every save_every generations)
};

/// The scratch scenario of one trial (each target on a fresh controller, objective task j seeded with
/// task_seed(seed, j)). Throws what IncrementalLearner throws.
ScenarioResult fit_scratch(const FittingExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                           const LearnerCallback& callback = {});
/// The pretrained scenario of one trial: basis then targets, all on one controller.
ScenarioResult fit_pretrained(const FittingExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                              const LearnerCallback& callback = {});
/// One trial of a scenario ("scratch" or "pretrained"): fit_scratch()'s or fit_pretrained()'s result, bit for bit,
/// also when resumed from any state that save reported. Throws ConfigError ("scenario"), StateError when the
/// resume state does not belong to this trial, and what IncrementalLearner throws.
ScenarioResult fit_trial(const FittingExperiment& experiment, const std::string& scenario, Evaluator& evaluator,
                         std::uint64_t seed, const TrialOptions& options = {});
/// Called from fit_trials() after every generation of every task of every trial; return false to stop that
/// trial (as LearnerCallback does). Called from worker threads: it must be thread-safe.
using TrialCallback = std::function<bool(std::uint64_t seed, std::size_t row, std::size_t task,
                                         const GenerationRecord& record, const Optimizer& optimizer)>;

/// One scenario ("scratch" or "pretrained") for each seed, the trials spread over `threads` OpenMP threads,
/// each trial with a SerialEvaluator: a fitting evaluation (about 10 us) is too short to share out within a
/// generation, so the trials are the unit of parallel work. Results in the order of seeds, the same bits for
/// any thread count. Throws ConfigError ("scenario", "threads"); a trial's exception is rethrown (the first
/// failing seed's) after every trial has ended.
std::vector<ScenarioResult> fit_trials(const FittingExperiment& experiment, const std::string& scenario,
                                       const std::vector<std::uint64_t>& seeds, int threads,
                                       const TrialCallback& callback = {});

/// Checkpoint support of fit_trials().
struct TrialsCheckpointing {
  std::vector<std::optional<TrialState>> resume;  ///< per seed, in the order of seeds (empty: none at all)
  std::uint64_t save_every = 0;                   ///< TrialOptions::save_every
  /// TrialOptions::save of trial `index` (into seeds). Called from worker threads: it must be thread-safe.
  std::function<void(std::size_t index, const TrialState&)> save;
};
/// fit_trials() with checkpoints: the same results, bit for bit, whether resumed or not. Throws ConfigError when
/// resume is neither empty nor of seeds' size.
std::vector<ScenarioResult> fit_trials(const FittingExperiment& experiment, const std::string& scenario,
                                       const std::vector<std::uint64_t>& seeds, int threads,
                                       const TrialCallback& callback, const TrialsCheckpointing& checkpointing);

/// Per scenario and function, over the trials: {"trials", "reached" (how many reached the threshold),
/// "epochs": {"mean", "median", "min", "max", "all"}, "error": {"mean", "max"}} (a trial that missed the
/// threshold counts with the epochs it used, the whole budget: the mean is then a lower bound), and for the
/// pretrained scenario "gating": the mean gating table over trials (rows: functions, columns: sub-controllers),
/// the paper's Figs. 5 and 6.
nlohmann::json fitting_summary(const std::vector<ScenarioResult>& trials);

/// {"experiment": settings, "objective": ..., "phases": [...], "inputs": [...], "targets": {name: [...]},
///  "summary": fitting_summary(trials), "trials": [ScenarioResult...]}: a self-describing results file.
nlohmann::json fitting_results_json(const FittingExperiment& experiment, const std::vector<ScenarioResult>& trials,
                                    bool with_timings = true);

/// The Task "fit:<NAME>": learning one target as a new row of a controller, the genotype being
/// [56 network parameters, g_0..g_k] (IncrementalTask's layout). Settings (all optional): "network",
/// "samples", "tau", the learner's region and bound fields ("init_lower", ..., "gating_upper"), and
/// "pretrained": the path of a saved controller (e.g. B1..B3) the target is learnt on top of (its tau is
/// used); without it the controller is empty (scratch).
class FitTask final : public Task {
 public:
  /// Throws ConfigError naming a bad setting, or when the pretrained file cannot be read; StateError when it
  /// is malformed.
  FitTask(const std::string& target, const nlohmann::json& settings);

  std::string name() const override { return "fit:" + target_; }
  SearchSpace search_space() const override { return task_->search_space(); }
  double evaluate(const Genotype& x, const EvalContext& context) const override { return task_->evaluate(x, context); }
  std::unique_ptr<Task> clone() const override { return std::make_unique<FitTask>(*this); }
  nlohmann::json describe() const override { return description_; }

  const IncrementalTask& incremental_task() const { return *task_; }

 private:
  std::string target_;
  nlohmann::json description_;
  std::shared_ptr<const IncrementalTask> task_;
};

/// "fit:B1" ... "fit:T4", "fit:T2-cubed-argument", for the task registry.
std::vector<TaskInfo> fit_task_infos();

}  // namespace compctl
