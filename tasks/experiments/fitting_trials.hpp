#pragma once
/// Many trials of a function-fitting scenario, one per seed, spread over OpenMP threads (the trial is the unit of
/// parallel work), optionally checkpointed and resumed.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "fitting_experiment.hpp"
#include "fitting_scenario.hpp"
#include "incremental_learner.hpp"

namespace compctl {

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

}  // namespace compctl
