#pragma once
/// The comparison study: several optimisers on the same task family and trial seeds, with the same budget,
/// summarised per optimiser; `compctl compare` is flags -> CompareSpec -> compare() -> files.
#include <compctl/core/evaluator.hpp>
#include <compctl/core/optimizer.hpp>
#include <compctl/core/run.hpp>
#include <compctl/tasks/task_family.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace compctl {

class UnitExecutor;

/// One optimiser's run on one trial seed.
struct CompareRun {
  std::string optimizer;
  int trial = 0;  ///< 0-based
  std::uint64_t seed = 0;
  RunResult result;
};

/// What a comparison asks for.
struct CompareSpec {
  std::shared_ptr<const TaskFamily> family;       ///< e.g. make_task_family("rosenbrock", {}) or a PlainTaskFamily
  std::vector<std::string> optimizers{"cma-es"};  ///< registry names
  nlohmann::json optimizer_parameters = nlohmann::json::object();  ///< keyed by optimiser name
  int trials = 11;                                                 ///< trial i (0-based) uses seed first_seed + i
  std::uint64_t first_seed = 1;
  std::optional<Budget> limits;      ///< none: the family's budget, else 10000 x dimension evaluations (no target)
  std::optional<double> target;      ///< none: the family's threshold (fitness, error); reward: success only
  std::vector<CompareRun> finished;  ///< runs done already (a resume), in the order optimiser then trial
};

/// What the comparison measures, from the family: the success rule and the target it uses.
struct CompareMeasure {
  ProblemMeasure kind = ProblemMeasure::fitness;
  std::optional<double> target;  ///< fitness, error: the fitness a run stops at; reward: the reward to reach

  bool success(const RunResult& r) const;
  /// The generations to the target (not for rewards): the run loop stops at the generation that reaches it.
  std::optional<std::uint64_t> epochs_to_target(const RunResult& r) const;
  std::string success_rule() const;
  nlohmann::json to_json() const;
};

/// A spec resolved and checked: every optimiser built once, the budget and measure decided.
struct ComparePlan {
  std::shared_ptr<const TaskFamily> family;
  std::vector<std::string> optimizers;
  nlohmann::json parameters;  ///< each optimiser's parameters() as built
  int trials = 0;
  std::uint64_t first_seed = 0;
  Budget budget;
  std::string budget_rule;  ///< "as given", the family's rule or compare's default
  CompareMeasure measure;
  bool compositional = false;  ///< the family is not a PlainTaskFamily

  /// The settings that decide the results (a checkpoint's identity).
  nlohmann::json identity() const;
};

/// Per optimiser, over its trials; quartiles of evaluations and epochs over the successful trials.
struct CompareSummary {
  std::string optimizer;
  int trials = 0;
  int successes = 0;
  double evals_q1 = 0, evals_median = 0, evals_q3 = 0;
  double epochs_q1 = 0, epochs_median = 0, epochs_q3 = 0;
  double best_median = 0;
  double reward_q1 = 0, reward_median = 0, reward_q3 = 0, reward_max = 0;  // over all trials
  double evaluations_median = 0;
  double seconds_median = 0;

  nlohmann::json to_json(const CompareMeasure& measure) const;
};

/// A gnuplot script (data read from compare_trials.dat in the same folder) and its size.
struct CompareFigure {
  std::string data;    ///< compare_trials.dat
  std::string script;  ///< without terminal and output lines
  int width = 0, height = 0;
};

/// The comparison's results.
struct CompareResult {
  ComparePlan plan;
  nlohmann::json evaluator;      ///< the evaluator's describe()
  std::vector<CompareRun> runs;  ///< optimiser then trial
  std::vector<CompareSummary> summaries;
  nlohmann::json bases = nlohmann::json::array();  ///< per seed, how the reference learner did on the basis
  std::size_t basis_tasks = 0, basis_reached = 0;

  /// compare.json (without "build").
  nlohmann::json to_json() const;
  /// compare.csv: one row per optimiser.
  std::string summary_csv() const;
  /// trials.csv: one row per run.
  std::string trials_csv() const;
  /// The summary table as printed.
  std::string table() const;
  /// The lines above the table: task, trials, measure, budget.
  std::string headline() const;
  /// Box plots per optimiser of the measure that matters.
  CompareFigure figure() const;
};

/// What compare() tells as it goes; every callback may be empty.
struct CompareCallbacks {
  std::function<void(const std::string&)> progress;  ///< a status line that the next one replaces
  std::function<void(const std::string&)> line;      ///< a line to keep
  /// A basis trained for a seed (compositional families): the controller file's JSON.
  std::function<void(std::uint64_t seed, const nlohmann::json& basis)> basis;
  /// Before the first run that is not in spec.finished: load the saved state of that run into the optimiser and
  /// return its record, or nullopt to start it afresh.
  std::function<std::optional<RunResult>(const std::string& optimizer, int trial, Optimizer&)> resume;
  /// After every generation of a run (for checkpoints).
  std::function<void(const CompareRun& under_way, const RunResult& so_far, const Optimizer&)> generation;
  /// After every run.
  std::function<void(const CompareRun&)> finished;
};

/// Resolves and checks spec (unknown optimiser, bad parameter, bad budget: ConfigError) without running.
ComparePlan plan_compare(const CompareSpec& spec);
/// Throws StateError when a finished run is not one of the plan's (optimiser, trial, seed), or is there twice.
void check_compare_finished(const ComparePlan& plan, const std::vector<CompareRun>& finished);
/// Runs the comparison: the same bits for the same spec, whatever the evaluator's thread count. With units (MPI
/// ranks: MpiUnitExecutor), each trial seed is a unit that trains its basis and runs every optimiser where it
/// runs, on one thread, and evaluator is not used; the same bits again, but only finished runs are checkpointed
/// (callbacks.resume and generation are not called). spec.family must then come from make_task_family().
CompareResult compare(const CompareSpec& spec, Evaluator& evaluator, const CompareCallbacks& callbacks = {},
                      UnitExecutor* units = nullptr);
/// One trial seed's runs from its unit description ("kind": "compare-trial"): what run_study_unit runs.
nlohmann::json run_compare_unit(const nlohmann::json& unit);
/// Writes dir/compare.json (with "build"), compare.csv, trials.csv and the figure; true when the PNG was made.
bool write_compare_files(const std::string& dir, const CompareResult& result);
/// Writes dir/basis/seed-<seed>.json: what CompareCallbacks::basis gets, for a folder of results.
void write_compare_basis(const std::string& dir, std::uint64_t seed, const nlohmann::json& basis);

}  // namespace compctl
