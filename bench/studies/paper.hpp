#pragma once
/// The paper reproduction as one call: experiment 1 (fit_study) then experiment 2 (snake_study over seeds), at a
/// reduced size or the paper's; `compctl paper` is flags -> PaperSpec -> paper_study() -> write_paper_files().
#include <compctl/studies/fit.hpp>
#include <compctl/studies/sensitivity.hpp>
#include <compctl/studies/snake.hpp>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace compctl {

class UnitExecutor;

/// The paper's sizes (section IV: 25 trials, 20000 epochs; section V: 600 episodes per style; it shows one snake
/// run, --full runs 25 seeds so that the report shows a distribution) and the reduced default's.
inline constexpr std::int64_t kPaperFitTrials = 25;
inline constexpr std::int64_t kPaperMaxEpochs = 20000;
inline constexpr std::int64_t kPaperEpisodes = 600;
inline constexpr std::int64_t kFullSnakeSeeds = 25;
inline constexpr std::int64_t kReducedFitTrials = 5;
inline constexpr std::int64_t kReducedSnakeSeeds = 3;
/// The epoch limit of the strict run beside the main one, at both sizes: under strict most of the paper's
/// optimiser's runs miss and go to the limit; at 20000 epochs that run alone took 27 of a 30-minute default run.
inline constexpr std::uint64_t kStrictBesideEpochs = 1000;
/// The sensitivity table's trials per cell (reduced, --full) and its epoch limit per function at both sizes: a
/// cell's cost is mostly its misses', so the limit bounds it (13.7 s of the default run, measured at a load of 4-5).
inline constexpr std::int64_t kReducedSensitivityTrials = 3;
inline constexpr std::int64_t kFullSensitivityTrials = 10;
inline constexpr std::uint64_t kSensitivityEpochs = 500;
/// The folders of experiment 2 under the results folder (and the names of its runs in PaperCallbacks): the paper's
/// optimiser's seeds, and random search's beside them.
inline constexpr char kSnakeFolder[] = "snake";
inline constexpr char kSnakeRandomSearchFolder[] = "snake-random-search";

/// What a paper run asks for.
struct PaperSpec {
  FittingExperiment fit;                          ///< experiment 1 (compctl paper: the paper's, optimiser rbm-es)
  SnakeExperiment snake;                          ///< experiment 2
  std::int64_t fit_trials = kReducedFitTrials;    ///< per scenario, seeds first_seed ..
  std::int64_t snake_seeds = kReducedSnakeSeeds;  ///< snake runs, seeds first_seed ..
  std::int64_t sensitivity_trials = kReducedSensitivityTrials;  ///< per cell of the sensitivity table
  std::uint64_t sensitivity_epochs = kSensitivityEpochs;        ///< its limit (at most experiment 1's)
  std::uint64_t first_seed = 1;
  int threads = 2;                  ///< same bits for any count
  bool full = false;                ///< recorded: the paper's sizes were asked for
  std::string out;                  ///< recorded: the results folder
  std::string checkpoint = "none";  ///< recorded: the checkpoint folder
  /// What an error message calls a setting by its key (optimizer, optimizer_params, fitting, snake); "" when the
  /// user did not give it. Empty: the keys.
  std::function<std::string(const std::string& key)> names;

  /// Experiment 1's FitSpec and seed's SnakeStudySpec, as paper_study() runs them.
  FitSpec fit_spec() const;
  /// The runs of experiment 1 beside the main one: label and spec (PaperFitBeside).
  std::vector<std::pair<std::string, FitSpec>> fit_beside_specs() const;
  SnakeStudySpec snake_spec(std::uint64_t seed) const;
  /// Experiment 2 of seed with random search instead (the same episodes; out: kSnakeRandomSearchFolder/seed-N).
  SnakeStudySpec snake_random_search_spec(std::uint64_t seed) const;
  /// The sensitivity table: experiment 1's settings, the paper's seeds, sensitivity_trials and _epochs.
  SensitivitySpec sensitivity_spec() const;
};

/// Experiment 1 run again beside the main run, with one thing changed: under the strict reading, or with
/// random search as the optimiser (the same seeds, reading and budget in epochs).
struct PaperFitBeside {
  std::string label;   ///< "strict" | "random-search"
  std::string folder;  ///< "fit-strict" | "fit-random-search"
  FitResult result;
  double seconds = 0;
};

/// What paper_study() tells as it goes, and the hooks of a checkpoint; every member may be empty. The fit hooks are
/// called for each run of experiment 1, named by its folder ("fit", then each PaperFitBeside::folder); the snake
/// hooks for each seed of experiment 2, named by its folder (kSnakeFolder, then kSnakeRandomSearchFolder).
struct PaperCallbacks {
  std::function<void(const std::string&)> progress;  ///< a status line that the next one replaces
  std::function<void(const std::string&)> line;      ///< a line to keep
  /// Before a run of experiment 1: may set spec.resume and spec.save_every, and callbacks.checkpoint.
  std::function<void(const std::string& folder, FitSpec&, FitCallbacks&)> before_fit;
  std::function<void(const std::string& folder, const FitResult&)> after_fit;
  /// Before the sensitivity table: may set spec.resume and callbacks.checkpoint.
  std::function<void(SensitivitySpec&, SensitivityCallbacks&)> before_sensitivity;
  /// Before a seed's training: the snake.json of this seed kept from before an interruption, taken instead of
  /// training (nullopt: train); may set spec.resume and the save hooks of callbacks.
  std::function<std::optional<nlohmann::json>(const std::string& folder, SnakeStudySpec&, SnakeStudyCallbacks&)>
      before_snake;
  std::function<void(const std::string& folder, const SnakeStudyResult&)> after_snake;
  /// With units, instead of before_snake: the snake.json of this seed kept from before an interruption (nullopt:
  /// train).
  std::function<std::optional<nlohmann::json>(const std::string& folder, const SnakeStudySpec&)> kept_snake;
};

/// One snake seed: its training (nullopt when taken from PaperCallbacks::before_snake) and its snake.json.
struct PaperSnakeRun {
  std::uint64_t seed = 0;
  std::optional<SnakeStudyResult> result;
  nlohmann::json json;
};

/// Both experiments' results.
struct PaperResult {
  PaperSpec spec;  ///< as run (without names)
  FitResult fit;
  std::vector<PaperFitBeside> fit_beside;  ///< strict (unless the main run's reading is strict), random-search
  SensitivityResult sensitivity;           ///< the sensitivity table (sensitivity.json)
  std::vector<PaperSnakeRun> snake;
  /// Experiment 2 with random search (the same seeds and episodes), for the verdict; empty when the main
  /// optimiser is random search.
  std::vector<PaperSnakeRun> snake_random;
  double fit_seconds = 0, snake_seconds = 0;  ///< fit_seconds: experiment 1 with its runs beside and the table

  /// paper.json's "settings": this run's.
  nlohmann::json settings_json() const;
  /// What this run changes relative to the paper, and why (paper.json's "reduced").
  nlohmann::json differences() const;
  /// paper.json without "build" and "command_line"; with them when given (non-null build).
  nlohmann::json to_json(const nlohmann::json& build = nullptr, const std::string& command_line = "") const;
};

/// paper.json's "paper_sizes": the paper's settings.
nlohmann::json paper_sizes_json();
/// Throws ConfigError (bad counts, experiment, optimiser name or parameter) naming the setting as spec.names does.
void check_paper_spec(const PaperSpec& spec);
/// Runs both experiments (check_paper_spec() first): the same bits for the same spec, whatever spec.threads. With
/// units (e.g. MPI ranks: MpiUnitExecutor), every fit trial (main run and those beside), sensitivity trial and snake
/// seed (and random search's) is a unit a rank runs whole; callbacks.before_snake is then not called (no seed is
/// checkpointed part-way, kept_snake instead); the same bits for any number of ranks.
PaperResult paper_study(const PaperSpec& spec, const PaperCallbacks& callbacks = {}, UnitExecutor* units = nullptr);
/// Creates dir and writes dir/fit/ (and a folder per run beside it), dir/snake/seed-N/ and
/// dir/snake-random-search/seed-N/ (the runs trained here), their summary.* and rewards figure, paper.json (with
/// "build"), sensitivity.json and report.md.
void write_paper_files(const std::string& dir, const PaperResult& result, const std::string& command_line = "");

}  // namespace compctl
