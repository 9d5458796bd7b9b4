#include "problem.hpp"

#include <compctl/core/error.hpp>
#include <compctl/tasks/registry.hpp>

namespace compctl::cli {

std::unique_ptr<Task> resolve_task(const Settings& settings) {
  nlohmann::json task_settings = settings.object("task_settings");
  if (settings.has("dim")) task_settings["dimension"] = settings.integer("dim", 10, 1, 100000);
  return make_task(settings.text("task", "sphere"), task_settings);
}

std::unique_ptr<Evaluator> resolve_evaluator(const Settings& settings) {
  const auto threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
  return make_evaluator(settings.text("evaluator", "openmp"), threads);
}

Budget resolve_budget(const Settings& settings, std::uint64_t default_evals) {
  Budget budget;
  budget.max_evaluations = static_cast<std::uint64_t>(settings.integer("max_evals", 0, 0, INT64_MAX));
  budget.max_generations = static_cast<std::uint64_t>(settings.integer("max_generations", 0, 0, INT64_MAX));
  budget.target = settings.number("target");
  budget.max_seconds = settings.number("max_seconds", 0.0);
  if (budget.max_seconds < 0.0) throw ConfigError(settings.source("max_seconds"), std::to_string(budget.max_seconds), "must be >= 0");
  if (!budget.max_evaluations && !budget.max_generations && budget.max_seconds == 0.0) budget.max_evaluations = default_evals;
  return budget;
}

nlohmann::json optimizer_parameters(const Settings& settings, const std::string& optimizer, bool keyed_by_name) {
  const nlohmann::json all = settings.object("optimizer_params");
  if (!keyed_by_name) return all;
  const auto it = all.find(optimizer);
  return it == all.end() ? nlohmann::json::object() : *it;
}

}  // namespace compctl::cli
