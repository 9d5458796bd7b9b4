#include "compositional_problem.hpp"

#include <algorithm>
#include <cmath>

#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/optimizer_registry.hpp>

#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/controllers/table_sub_controller.hpp>
#include <compctl/tasks/experiments/snake_controller_file.hpp>
#include "snake_locomotion.hpp"

namespace compctl {
namespace {

constexpr const char* kRegion[] = {"init_lower", "init_upper", "gating_init_lower", "gating_init_upper",
                                   "lower",      "upper",      "gating_lower",      "gating_upper"};

nlohmann::json region_fields(const nlohmann::json& settings) {
  nlohmann::json region = nlohmann::json::object();
  for (const char* key : kRegion)
    if (settings.contains(key)) region[key] = settings[key];
  return region;
}

// "basis_learner" over the experiment's defaults. An unknown optimiser or a bad parameter fails here, before
// anything is trained.
LearnerSettings read_basis_learner(const std::string& owner, const nlohmann::json& settings, LearnerSettings defaults,
                                   const SearchSpace& space) {
  const std::string field = owner + ".basis_learner";
  if (settings.contains("basis_learner")) {
    const nlohmann::json& overrides = settings["basis_learner"];
    if (!overrides.is_object()) throw ConfigError(field, overrides.dump(), "must be a JSON object of learner settings");
    nlohmann::json merged = defaults.to_json();
    for (const auto& [key, value] : overrides.items()) merged[key] = value;
    defaults = LearnerSettings::from_json(merged, field);
  }
  defaults.validate(field);
  try {
    make_optimizer(defaults.optimizer, space, defaults.optimizer_parameters, 1);
  } catch (const ConfigError& e) {
    const std::string why = std::string(e.what()).substr(e.field().size() + e.value().size() + 7);
    throw ConfigError(
        field + "." +
            (e.field() == "optimizer" ? std::string("optimizer") : "optimizer_parameters (" + e.field() + ")"),
        e.value(), why);
  }
  return defaults;
}

nlohmann::json basis_record(const nlohmann::json& family, std::uint64_t seed, const std::vector<TaskResult>& tasks) {
  nlohmann::json results = nlohmann::json::array();
  for (const auto& t : tasks) {
    nlohmann::json j = t.to_json(false);
    j.erase("outputs");  // the controller file recomputes them
    results.push_back(std::move(j));
  }
  return {{"family", family},
          {"seed", seed},
          {"task_seed", "basis task j is trained with IncrementalLearner::task_seed(seed, j)"},
          {"tasks", results}};
}

// Trains tasks 0 .. count - 1 of objective on controller, task j with task_seed(seed, j).
std::vector<TaskResult> train_basis(CompositionalController& controller, const ControllerObjective& objective,
                                    std::size_t count, const SubController& prototype, const LearnerSettings& learner,
                                    Evaluator& evaluator, std::uint64_t seed, const BasisCallback& progress) {
  IncrementalLearner trainer(learner, evaluator);
  if (progress)
    trainer.on_generation([&](std::size_t, std::size_t task, const GenerationRecord& record, const Optimizer&) {
      progress({seed, objective.task_name(task), task, count, record.generation, record.best_fitness});
      return true;
    });
  std::vector<TaskResult> results;
  for (std::size_t j = 0; j < count; ++j)
    results.push_back(trainer.learn_task(controller, objective, j, prototype, IncrementalLearner::task_seed(seed, j)));
  return results;
}

}  // namespace

FamilyBudget fitting_budget(Eigen::Index dimension) {
  const auto population = static_cast<std::uint64_t>(4 + std::floor(3.0 * std::log(static_cast<double>(dimension))));
  const std::uint64_t epochs = LearnerSettings{}.max_epochs;
  std::string rule = std::to_string(epochs) + " epochs (the paper's limit) x " + std::to_string(population);
  rule += " (the CMA-ES default population 4 + floor(3 ln d) for dimension " + std::to_string(dimension) + ")";
  return FamilyBudget{epochs * population, rule};
}

double fitting_threshold() { return *LearnerSettings{}.threshold; }

FamilyBudget snake_budget() {
  return FamilyBudget{600, "600 episodes (the paper's per style; one evaluation is one episode)"};
}

std::vector<std::string> fit_basis_of(const std::string& target) {
  fitting_target(target);
  std::vector<std::string> order = basis_names();
  for (const auto& t : target_names()) order.push_back(t);
  const std::string position = target == "T2-cubed-argument" ? std::string("T2") : target;
  const auto it = std::find(order.begin(), order.end(), position);
  return std::vector<std::string>(order.begin(), it);
}

std::vector<SnakeStyle> snake_basis_of(SnakeStyle style) {
  const std::vector<SnakeStyle> order = {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right};
  return std::vector<SnakeStyle>(order.begin(), std::find(order.begin(), order.end(), style));
}

// ---------------------------------------------------------------------------------------------------------
// fit:<NAME>

FitFamily::FitFamily(const std::string& target, const nlohmann::json& settings) : target_(target) {
  const std::string owner = "fit:" + target;
  basis_ = fit_basis_of(target);
  if (!settings.is_object()) throw ConfigError(owner, settings.dump(), "task settings must be a JSON object");
  reject_unknown_keys(settings, owner,
                      {"network", "samples", "tau", "basis_learner", "init_lower", "init_upper", "gating_init_lower",
                       "gating_init_upper", "lower", "upper", "gating_lower", "gating_upper"});
  row_learner_ = LearnerSettings::from_json(region_fields(settings), owner);
  network_ =
      RecurrentNetworkSettings::from_json(settings.value("network", nlohmann::json::object()), owner + ".network");
  if (network_.inputs != 1)
    throw ConfigError(owner + ".network.inputs", std::to_string(network_.inputs),
                      "the cosine is the one input: must be 1");
  samples_ = FittingSamples::from_json(settings.value("samples", nlohmann::json::object()));
  if (settings.contains("tau")) {
    if (!settings["tau"].is_number()) throw ConfigError(owner + ".tau", settings["tau"].dump(), "must be a number");
    tau_ = settings["tau"].get<double>();
  }
  if (!std::isfinite(tau_) || tau_ < 0.0)
    throw ConfigError(owner + ".tau", settings["tau"].dump(), "must be finite and >= 0");
  threshold_ = fitting_threshold();
  basis_learner_ = read_basis_learner(owner, settings, LearnerSettings{}, search_space());
}

SearchSpace FitFamily::search_space() const {
  return row_search_space(RecurrentNetwork(network_).parameter_count(), basis_.size(), row_learner_);
}

std::optional<FamilyBudget> FitFamily::default_budget() const { return fitting_budget(dimension()); }

nlohmann::json FitFamily::describe() const {
  nlohmann::json j = {
      {"name", name()},
      {"family", "compositional"},
      {"basis", basis_},
      {"basis_learner", basis_learner_.to_json()},
      {"network", network_.to_json()},
      {"samples", {{"steps", samples_.steps}, {"period", samples_.period}}},
      {"tau", double_to_json(tau_)},
      {"threshold", double_to_json(threshold_)},
      {"basis_seed", "basis task j of trial seed s is trained with IncrementalLearner::task_seed(s, j)"}};
  const nlohmann::json resolved = row_learner_.to_json();
  for (const char* key : kRegion) j[key] = resolved[key];
  return j;
}

SeededProblem FitFamily::problem(std::uint64_t seed, Evaluator& evaluator, const BasisCallback& progress) const {
  std::vector<std::string> order = basis_;
  order.push_back(target_);
  const FunctionFitting objective(order, samples_);
  const RecurrentNetwork prototype(network_);
  CompositionalController controller(tau_);
  const std::vector<TaskResult> trained =
      train_basis(controller, objective, basis_.size(), prototype, basis_learner_, evaluator, seed, progress);
  SeededProblem problem;
  problem.task = std::make_shared<IncrementalTask>(controller, objective, basis_.size(), prototype, row_learner_);
  if (!basis_.empty()) {
    problem.basis = controller.to_json();
    problem.basis["basis"] = basis_record(describe(), seed, trained);
  }
  return problem;
}

// ---------------------------------------------------------------------------------------------------------
// snake:<style>

SnakeFamily::SnakeFamily(const std::string& style, const nlohmann::json& settings) {
  const std::string owner = "snake:" + style;
  try {
    style_ = parse_snake_style(style);
  } catch (const ConfigError&) {
    throw ConfigError("task", "'" + owner + "'", "unknown style: snake:straight, snake:left or snake:right");
  }
  if (!settings.is_object()) throw ConfigError(owner, settings.dump(), "task settings must be a JSON object");
  reject_unknown_keys(settings, owner,
                      {"snake", "cpg", "episode", "table", "tau", "basis_learner", "init_lower", "init_upper",
                       "gating_init_lower", "gating_init_upper", "lower", "upper", "gating_lower", "gating_upper"});
  nlohmann::json locomotion = nlohmann::json::object();
  for (const char* key : {"snake", "cpg", "episode", "table"})
    if (settings.contains(key)) locomotion[key] = settings[key];
  std::vector<std::string> styles;
  for (SnakeStyle s : snake_basis_of(style_)) styles.push_back(to_string(s));
  styles.push_back(to_string(style_));
  locomotion["styles"] = styles;
  locomotion_ = SnakeLocomotionSettings::from_json(locomotion);
  if (settings.contains("tau")) {
    if (!settings["tau"].is_number()) throw ConfigError(owner + ".tau", settings["tau"].dump(), "must be a number");
    tau_ = settings["tau"].get<double>();
  }
  if (!std::isfinite(tau_) || tau_ < 0.0)
    throw ConfigError(owner + ".tau", settings["tau"].dump(), "must be finite and >= 0");
  LearnerSettings defaults = SnakeExperiment::default_learner();
  defaults.record_history = false;
  nlohmann::json row = defaults.to_json();
  const nlohmann::json region = region_fields(settings);
  for (const auto& [key, value] : region.items()) row[key] = value;
  row_learner_ = LearnerSettings::from_json(row, owner);
  basis_learner_ = read_basis_learner(owner, settings, defaults, search_space());
}

SearchSpace SnakeFamily::search_space() const {
  return row_search_space(locomotion_.prototype().parameter_count(), locomotion_.styles.size() - 1, row_learner_);
}

std::optional<FamilyBudget> SnakeFamily::default_budget() const { return snake_budget(); }

nlohmann::json SnakeFamily::describe() const {
  std::vector<std::string> basis;
  for (std::size_t i = 0; i + 1 < locomotion_.styles.size(); ++i) basis.push_back(to_string(locomotion_.styles[i]));
  nlohmann::json j = {
      {"name", name()},
      {"family", "compositional"},
      {"basis", basis},
      {"basis_learner", basis_learner_.to_json()},
      {"locomotion", locomotion_.to_json()},
      {"tau", double_to_json(tau_)},
      {"basis_seed", "basis style j of trial seed s is trained with IncrementalLearner::task_seed(s, j)"}};
  const nlohmann::json resolved = row_learner_.to_json();
  for (const char* key : kRegion) j[key] = resolved[key];
  return j;
}

SeededProblem SnakeFamily::problem(std::uint64_t seed, Evaluator& evaluator, const BasisCallback& progress) const {
  const SnakeLocomotion objective(locomotion_);
  const TableSubController prototype = locomotion_.prototype();
  const std::size_t row = locomotion_.styles.size() - 1;
  CompositionalController controller(tau_);
  const std::vector<TaskResult> trained =
      train_basis(controller, objective, row, prototype, basis_learner_, evaluator, seed, progress);
  SeededProblem problem;
  problem.task = std::make_shared<IncrementalTask>(controller, objective, row, prototype, row_learner_);
  if (row > 0) {
    SnakeLocomotionSettings basis_settings = locomotion_;
    basis_settings.styles.pop_back();
    problem.basis = snake_controller_json(controller, basis_settings);
    problem.basis["basis"] = basis_record(describe(), seed, trained);
  }
  return problem;
}

}  // namespace compctl
