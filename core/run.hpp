#pragma once
/// The run loop: ask, evaluate, tell, record, until a budget, the target or the optimiser stops it.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "evaluator.hpp"
#include "optimizer.hpp"
#include "stop_reason.hpp"
#include "task.hpp"

namespace compctl {

/// When to stop. Zero means "no limit". The evaluation budget is checked before each generation, so the
/// last generation may overshoot it by less than one population.
struct Budget {
  std::uint64_t max_evaluations = 0;
  std::uint64_t max_generations = 0;
  std::optional<double> target;  ///< stop once the best fitness is <= target
  double max_seconds = 0.0;      ///< wall time; the only budget whose outcome depends on the machine

  /// Throws ConfigError when no limit at all is set, or a limit is negative or NaN.
  void validate() const;
  nlohmann::json to_json() const;
};

/// One row of a run's history.
struct GenerationRecord {
  std::uint64_t generation = 0;   ///< 1-based
  std::uint64_t evaluations = 0;  ///< total so far
  double best_fitness = 0.0;      ///< best so far
  double generation_best = 0.0;   ///< best of this generation (kWorstFitness if all were non-finite)
  double generation_median = 0.0;
  std::uint64_t non_finite = 0;  ///< total so far
  double seconds = 0.0;          ///< wall time so far

  nlohmann::json to_json(bool with_timings = true) const;
  static GenerationRecord from_json(const nlohmann::json& j);
};

/// Called after every generation; return false to stop the run (StopReason::callback).
using GenerationCallback = std::function<bool(const GenerationRecord&, const Optimizer&)>;

/// The record of a run, and also the run loop's state: pass it back in RunOptions::resume to go on.
struct RunResult {
  Best best;
  std::uint64_t evaluations = 0;
  std::uint64_t generations = 0;
  std::optional<std::uint64_t> evaluations_to_target;  ///< evaluations when the target was first reached
  std::uint64_t non_finite = 0;
  StopReason stop_reason = StopReason::none;
  double seconds = 0.0;
  std::vector<GenerationRecord> history;

  /// with_timings = false leaves out every wall-time field, for bit-for-bit comparisons of runs.
  nlohmann::json to_json(bool with_timings = true) const;
  static RunResult from_json(const nlohmann::json& j);
};

/// Called after every generation with the run's record so far (stop_reason none) and the optimiser, before
/// the GenerationCallbacks: what a checkpoint needs to continue the run (RunOptions::resume). After a stop
/// request (core/stop.hpp) the last call has stop_reason interrupted: save it now, as a run under way.
using RunStateCallback = std::function<void(const RunResult& so_far, const Optimizer& optimizer)>;

struct RunOptions {
  Budget budget;
  std::vector<GenerationCallback> callbacks;
  std::vector<RunStateCallback> state_callbacks;
  bool record_history = true;
  std::optional<RunResult> resume;  ///< continue from this record (its optimiser state loaded already)
};

/// Runs optimizer on task until a stop; evaluations draw their noise from the optimiser's seed (a run's seed
/// is given once, to make_optimizer). Throws EvaluationError when a task throws (the optimiser is not
/// told that generation), ConfigError when the budget is invalid or the dimensions differ, Interrupted at the
/// first generation boundary after request_stop().
RunResult run(Optimizer& optimizer, const Task& task, Evaluator& evaluator, const RunOptions& options);

}  // namespace compctl
