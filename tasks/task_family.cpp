#include "task_family.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/registry.hpp>

#include "compositional_problem.hpp"
#include "fit_task.hpp"
#include "fitting_objective.hpp"
#include "registry.hpp"

namespace compctl {

const char* measure_name(ProblemMeasure measure) {
  switch (measure) {
    case ProblemMeasure::fitness:
      return "fitness";
    case ProblemMeasure::error:
      return "error";
    case ProblemMeasure::reward:
      return "reward";
  }
  return "fitness";
}

std::optional<double> PlainTaskFamily::threshold() const {
  if (threshold_) return threshold_;
  if (measure_ == ProblemMeasure::reward) return std::nullopt;
  if (const std::optional<double> optimum = task_->known_optimum()) return *optimum + 1e-8;
  return std::nullopt;
}

namespace {

// "fit:<NAME>": the compositional family, or with "pretrained" or "basis": "none" the fixed task's.
std::unique_ptr<TaskFamily> make_fit_family(const std::string& name, const nlohmann::json& s) {
  const std::string target = name.substr(4);
  bool known = false;
  for (const auto& t : fitting_targets()) known = known || t.name == target;
  if (!known || !s.is_object()) return std::make_unique<PlainTaskFamily>(make_task(name, s));
  // A fixed basis from a file, or none: the same problem for every seed, the registered FitTask.
  const bool fixed = s.contains("pretrained");
  if (s.contains("basis")) {
    if (s["basis"] != "none" && s["basis"] != "trained")
      throw ConfigError(name + ".basis", s["basis"].dump(),
                        "must be \"trained\" (per trial seed, the default) or \"none\" (scratch)");
    if (fixed) throw ConfigError(name + ".basis", s["basis"].dump(), "leave it out with \"pretrained\"");
  }
  nlohmann::json rest = s;
  rest.erase("basis");
  if (!fixed && s.value("basis", std::string("trained")) == "trained") return std::make_unique<FitFamily>(target, rest);
  // The family's objective on a basis fixed for every seed: the same measure, threshold and budget rule.
  std::unique_ptr<Task> task = make_task(name, rest);
  const FamilyBudget budget = fitting_budget(task->dimension());
  return std::make_unique<PlainTaskFamily>(std::move(task), ProblemMeasure::error, fitting_threshold(), budget);
}

std::vector<TaskFamilyKind> builtin_family_kinds() {
  std::vector<TaskFamilyKind> all;
  all.push_back({"fit", make_fit_family});
  all.push_back({"snake", [](const std::string& name, const nlohmann::json& s) -> std::unique_ptr<TaskFamily> {
                   return std::make_unique<SnakeFamily>(name.substr(6), s);
                 }});
  all.push_back({"snake-table", [](const std::string& name, const nlohmann::json& s) -> std::unique_ptr<TaskFamily> {
                   return std::make_unique<PlainTaskFamily>(make_task(name, s), ProblemMeasure::reward, std::nullopt,
                                                            snake_budget());
                 }});
  return all;
}

Registry<TaskFamilyKind>& family_kinds() {
  // Never destroyed: families may be made while other static objects are torn down.
  static auto* instance = new Registry<TaskFamilyKind>(&TaskFamilyKind::prefix, "register_task_family_kind",
                                                       "a family kind", builtin_family_kinds());
  return *instance;
}

}  // namespace

void register_task_family_kind(TaskFamilyKind kind) { family_kinds().add(std::move(kind)); }

std::unique_ptr<TaskFamily> make_task_family(const std::string& name, const nlohmann::json& settings) {
  const nlohmann::json given = settings.is_null() ? nlohmann::json::object() : settings;
  std::unique_ptr<TaskFamily> family;
  const std::size_t colon = name.find(':');
  if (colon != std::string::npos) {
    if (const std::optional<TaskFamilyKind> kind = family_kinds().find(name.substr(0, colon)))
      family = kind->make(name, given);
  }
  if (!family) family = std::make_unique<PlainTaskFamily>(make_task(name, given));
  family->recipe_ = {{"task", name}, {"settings", given}};
  return family;
}

std::unique_ptr<TaskFamily> task_family_from_recipe(const nlohmann::json& recipe) {
  if (!recipe.is_object() || !recipe.contains("task") || !recipe["task"].is_string() || !recipe.contains("settings"))
    throw ConfigError("family.recipe", recipe.dump(),
                      "must be {\"task\": name, \"settings\": {...}} (a family made by make_task_family)");
  return make_task_family(recipe["task"].get<std::string>(), recipe["settings"]);
}

std::vector<TaskFamilyInfo> task_family_infos() {
  std::vector<TaskFamilyInfo> all;
  for (const auto& t : fitting_targets()) {
    std::string basis;
    for (const auto& b : fit_basis_of(t.name)) {
      if (!basis.empty()) basis += ",";
      basis += b;
    }
    // Built piecewise: GCC 12 warns falsely (-Wrestrict) on long chains of + on temporaries.
    std::string summary = "learn " + t.formula;
    summary += " on a basis trained per trial seed (";
    summary += basis.empty() ? std::string("none") : basis;
    summary += "); measure: epochs to error <= 0.9";
    all.push_back({"fit:" + t.name, summary});
  }
  for (SnakeStyle style : {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right}) {
    std::string basis;
    for (SnakeStyle b : snake_basis_of(style)) {
      if (!basis.empty()) basis += ",";
      basis += to_string(b);
    }
    std::string summary = "the " + to_string(style);
    summary += " style on a basis trained per trial seed (";
    summary += basis.empty() ? std::string("none") : basis;
    summary += "); measure: reward";
    all.push_back({"snake:" + to_string(style), summary});
  }
  return all;
}

}  // namespace compctl
