#pragma once
/// The figures of the function-fitting experiment, as the paper draws them: learned vs target (Fig. 4),
/// epochs scratch vs pretrained (Fig. 5), the gating table in log scale (Fig. 6), and forgetting.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <compctl/tasks/experiments/fitting_scenario.hpp>
#include <compctl/tasks/fitting_objective.hpp>

namespace compctl {

/// Writes the figures' data, scripts and PNGs into out. report is the fit.json content (its summary and,
/// when present, its forgetting tables are drawn).
void write_fit_figures(const std::string& out, const FunctionFitting& objective,
                       const std::vector<ScenarioResult>& results, const nlohmann::json& report);

}  // namespace compctl
