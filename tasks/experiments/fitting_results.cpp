#include "fitting_results.hpp"

#include <algorithm>
#include <compctl/core/json.hpp>
#include <compctl/core/statistics.hpp>
#include <map>
#include <string>

namespace compctl {

nlohmann::json fitting_summary(const std::vector<ScenarioResult>& trials) {
  // scenario -> function -> the trials' results, in the order first seen.
  std::map<std::string, std::vector<std::string>> order;
  std::map<std::string, std::map<std::string, std::vector<const TaskResult*>>> by;
  std::map<std::string, std::vector<Eigen::MatrixXd>> tables;
  for (const auto& trial : trials) {
    for (const auto& r : trial.tasks) {
      auto& list = by[trial.scenario][r.name];
      if (list.empty()) order[trial.scenario].push_back(r.name);
      list.push_back(&r);
    }
    if (trial.scenario == "pretrained" && trial.controllers.size() == 1)
      tables[trial.scenario].push_back(trial.controllers[0].gating_table());
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [scenario, names] : order) {
    nlohmann::json functions = nlohmann::json::object();
    for (const auto& name : names) {
      const auto& list = by[scenario][name];
      std::vector<double> epochs;
      double error_sum = 0.0, error_max = 0.0;
      int reached = 0;
      for (const TaskResult* r : list) {
        epochs.push_back(static_cast<double>(r->epochs));
        error_sum += r->error;
        error_max = std::max(error_max, r->error);
        reached += r->reached_threshold ? 1 : 0;
      }
      std::vector<double> sorted = epochs;
      std::sort(sorted.begin(), sorted.end());
      const std::size_t m = sorted.size();
      double sum = 0.0;
      for (double e : epochs) sum += e;
      functions[name] = {{"trials", m},
                         {"reached", reached},
                         {"epochs",
                          {{"mean", sum / static_cast<double>(m)},
                           {"median", compctl::median(epochs)},  // whole numbers: exact either way
                           {"min", sorted.front()},
                           {"max", sorted.back()},
                           {"all", epochs}}},
                         {"error", {{"mean", error_sum / static_cast<double>(m)}, {"max", error_max}}}};
    }
    nlohmann::json entry = {{"functions", functions}, {"order", names}};
    const auto& t = tables[scenario];
    bool same_shape = !t.empty();
    for (const auto& table : t) same_shape = same_shape && table.rows() == t[0].rows();
    if (same_shape) {
      Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(t[0].rows(), t[0].cols());
      for (const auto& table : t) mean += table;
      entry["gating"] = matrix_to_json(mean / static_cast<double>(t.size()));
    }
    out[scenario] = entry;
  }
  return out;
}

nlohmann::json fitting_results_json(const FittingExperiment& experiment, const std::vector<ScenarioResult>& trials,
                                    bool with_timings) {
  const FunctionFitting objective = experiment.objective();
  nlohmann::json targets = nlohmann::json::object();
  for (std::size_t j = 0; j < objective.task_count(); ++j)
    targets[objective.task_name(j)] = vector_to_json(objective.target(j));
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& trial : trials) rows.push_back(trial.to_json(with_timings));
  return {{"experiment", experiment.to_json()},
          {"objective", objective.describe()},
          {"phases", vector_to_json(objective.phases())},
          {"inputs", vector_to_json(objective.inputs(0).row(0).transpose())},
          {"targets", targets},
          {"summary", fitting_summary(trials)},
          {"trials", rows}};
}

}  // namespace compctl
