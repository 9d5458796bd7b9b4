#pragma once
/// `compctl bbob` as a library call: every (optimiser, function, dimension, instance) of COCO's bbob suite
/// with independent restarts, logged in COCO's bbob format (cocopp reads it), plus our own figures and tables.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace compctl {

class UnitExecutor;

/// What a bbob campaign asks for.
struct BbobSpec {
  std::vector<std::string> optimizers{"cma-es"};
  nlohmann::json optimizer_params = nlohmann::json::object();  ///< parameters keyed by optimiser name
  std::vector<int> functions;                                  ///< default 1..24
  std::vector<int> dimensions{2, 3, 5, 10, 20};
  std::vector<int> instances;      ///< COCO instance numbers, default 1..15
  double budget_multiplier = 1e4;  ///< evaluations per problem: multiplier x dimension
  std::uint64_t seed = 1;
  int threads = 1;      ///< problems run in parallel (OpenMP); results do not depend on it
  std::string out;      ///< results folder: out/coco/<optimiser>/ holds COCO's files
  bool resume = false;  ///< keep the problems already finished in out (their part files), run the rest

  /// Fills the defaults; throws ConfigError naming the field for bad values or unknown optimisers.
  void validate();
};

/// One problem's run, over all its restarts.
struct BbobRun {
  std::string optimizer;
  int function = 0, dimension = 0, instance = 0;
  std::uint64_t evaluations = 0;    ///< within the budget
  int restarts = 0;                 ///< runs after the first
  double best_delta = 0.0;          ///< best f - f_opt
  std::vector<std::uint64_t> hits;  ///< per target of bbob_targets(): the evaluation that reached it, 0 if none

  nlohmann::json to_json() const;
  static BbobRun from_json(const nlohmann::json& j);
};

/// A campaign's runs.
struct BbobResult {
  std::vector<BbobRun> runs;  ///< sorted by optimiser (spec order), function, dimension, instance
  double seconds = 0.0;
  int resumed = 0;  ///< problems taken from a previous run's files
};

/// COCO's 51 targets 10^2, 10^1.8, ..., 10^-8 (f - f_opt).
std::vector<double> bbob_targets();

/// Runs every problem of spec (validated) and writes out/coco/<optimiser>/ in COCO's format (.info, data_f*/
/// .dat, .tdat, .rdat) and out/bbob-runs.json. progress(done, total) is called from one thread. The problems
/// run on executor (MPI ranks: MpiUnitExecutor), or on spec.threads threads when it is null; same bits either way.
BbobResult run_bbob(const BbobSpec& spec, const std::function<void(int, int)>& progress = {},
                    UnitExecutor* executor = nullptr);

/// One problem of a campaign, from its unit description ("kind": "bbob-problem"): what run_study_unit runs.
nlohmann::json run_bbob_unit(const nlohmann::json& unit);

/// Figures (runtime ECDFs per dimension, overall and per function group), the aRT table and report.md in dir.
/// Returns the names of the files written.
std::vector<std::string> write_bbob_report(const BbobSpec& spec, const BbobResult& result, const std::string& dir);

}  // namespace compctl
