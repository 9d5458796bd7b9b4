#pragma once
/// Function fitting's summary statistics over trials and its self-describing results file (fit.json).
#include <nlohmann/json.hpp>
#include <vector>

#include "fitting_experiment.hpp"
#include "fitting_scenario.hpp"

namespace compctl {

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

}  // namespace compctl
