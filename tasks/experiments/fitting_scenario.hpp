#pragma once
/// One trial of a function-fitting scenario (scratch: each target on a fresh controller; pretrained: basis then
/// targets on one), its result, and its state part-way for checkpoints and resuming.
#include <compctl/core/evaluator.hpp>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <compctl/tasks/controllers/compositional_controller.hpp>
#include "fitting_experiment.hpp"
#include "incremental_learner.hpp"

namespace compctl {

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

}  // namespace compctl
