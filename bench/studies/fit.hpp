#pragma once
/// The paper's first experiment (incremental learning of periodic functions): both scenarios over N trials, and the
/// monolithic baselines' forgetting tables; `compctl fit` is flags -> FitSpec -> fit_study() -> files.
#include <compctl/tasks/experiments/fitting_experiment.hpp>
#include <compctl/tasks/experiments/fitting_scenario.hpp>
#include <compctl/tasks/experiments/monolithic_baselines.hpp>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace compctl {

class UnitExecutor;

/// The reading fit and paper run unless told: the one under which the paper's RBM-ES learns its targets, as the
/// paper reports that it does (README, "Experiment 1's reading").
inline constexpr const char* kDefaultReading = "coarse";

/// experiment (a "fitting" settings object) with its reading set: reading when given (ConfigError naming source
/// when unknown, or when the object's samples are another reading's), else the object's own samples or reading,
/// else kDefaultReading.
nlohmann::json with_reading(nlohmann::json experiment, const std::optional<std::string>& reading,
                            const std::string& source);

/// Per scenario, every trial's saved state in the order of seeds (nullopt: not begun).
using FitTrialStates = std::map<std::string, std::vector<std::optional<TrialState>>>;

/// What a fit study asks for.
struct FitSpec {
  FittingExperiment experiment;  ///< the paper's settings; optimiser cma-es (compctl fit: rbm-es)
  int trials = 25;               ///< trial i (0-based) uses seed first_seed + i
  std::uint64_t first_seed = 1;  ///< trial 0's seed
  int threads = 2;               ///< trials run in parallel; same bits for any count
  std::vector<std::string> scenarios{"scratch", "pretrained"};  ///< each at most once
  int baselines = 0;             ///< the monolithic baselines on the first this many seeds (needs "pretrained")
  FitTrialStates resume;         ///< a resume: read_fit_checkpoint() of a saved state (empty: start afresh)
  std::uint64_t save_every = 0;  ///< FitCallbacks::checkpoint also every this many generations of a task (0: tasks)

  /// The settings that decide the results (a checkpoint's identity).
  nlohmann::json identity() const;
};

/// The monolithic baselines of one seed against its pretrained compositional controller.
struct FitForgetting {
  std::uint64_t seed = 0;
  ForgettingTable table;
};

/// The fit study's results.
struct FitResult {
  FitSpec spec;                           ///< as run (without resume)
  std::vector<ScenarioResult> trials;     ///< scenario then seed, in the spec's order
  MonolithicSettings baseline_settings;   ///< the learner's settings, the baselines' sizes
  std::vector<FitForgetting> forgetting;  ///< one per baseline seed
  nlohmann::json units;                   ///< how the trials ran when as units (describe_units()); null: on threads

  /// fit.json (without "build").
  nlohmann::json to_json() const;
  /// fit.csv: one row per task of every trial.
  std::string trials_csv() const;
  /// summary.txt: epochs to the threshold per function and scenario, as printed.
  std::string summary_table() const;
  /// fit.json's "forgetting": one table per baseline seed.
  nlohmann::json forgetting_json() const;
};

/// What fit_study() tells as it goes; each may be empty, and is called by one thread at a time (maybe a worker).
struct FitCallbacks {
  std::function<void(const std::string&)> progress;  ///< a status line that the next one replaces
  std::function<void(const std::string&)> line;      ///< a line to keep
  /// The whole checkpoint state as JSON text, after every finished task and every spec.save_every generations.
  std::function<void(const std::string& state)> checkpoint;
};

/// Throws ConfigError (unknown or repeated scenario, baselines without pretrained, bad counts or experiment).
void check_fit_spec(const FitSpec& spec);
/// Reads a state that FitCallbacks::checkpoint wrote, for FitSpec::resume. Throws StateError or a JSON error.
FitTrialStates read_fit_checkpoint(const FitSpec& spec, const nlohmann::json& state);
/// The trials that a state FitCallbacks::checkpoint wrote has finished, as fit.json lists trials: an interrupted
/// study's partial results. Throws StateError or a JSON error.
nlohmann::json fit_finished_trials(const FitSpec& spec, const std::string& state);
/// Runs the study (check_fit_spec() first): the same bits for the same spec, whatever spec.threads. With units (e.g.
/// MPI ranks), each trial of each scenario is a unit a rank runs whole ("fit-trial"), the same bits for any number of
/// ranks; the checkpoint then records finished trials only. The baselines run here.
FitResult fit_study(const FitSpec& spec, const FitCallbacks& callbacks = {}, UnitExecutor* units = nullptr);
/// Runs a fit-trial unit: {"experiment", "scenario", "seed", "resume": TrialState or null} -> the ScenarioResult.
nlohmann::json run_fit_trial_unit(const nlohmann::json& unit);
/// Creates dir and writes dir/fit.json (with "build"), fit.csv, summary.txt and the figures' data, scripts and PNGs.
void write_fit_files(const std::string& dir, const FitResult& result);

}  // namespace compctl
