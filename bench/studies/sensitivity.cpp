#include "sensitivity.hpp"

#include <chrono>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/names.hpp>
#include <compctl/core/statistics.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/core/units.hpp>
#include <compctl/tasks/experiments/fitting_scenario.hpp>
#include <compctl/tasks/fitting_reading.hpp>

namespace compctl {

std::vector<std::string> SensitivitySpec::reading_names() const {
  if (!readings.empty()) return readings;
  std::vector<std::string> names;
  for (const auto& r : fitting_readings()) names.push_back(r.name);
  return names;
}

std::vector<std::string> SensitivitySpec::function_names() const {
  if (!functions.empty()) return functions;
  std::vector<std::string> names = {basis_names().front()};
  for (const auto& t : target_names()) names.push_back(t);
  return names;
}

std::vector<std::pair<std::string, nlohmann::json>> SensitivitySpec::optimizers() const {
  std::vector<std::pair<std::string, nlohmann::json>> list;
  for (double v : variances) list.emplace_back("rbm-es", nlohmann::json{{"variance", v}});
  list.emplace_back("cma-es", nlohmann::json::object());
  return list;
}

std::size_t SensitivitySpec::unit_count() const {
  return reading_names().size() * optimizers().size() * static_cast<std::size_t>(trials);
}

FittingExperiment SensitivitySpec::cell_experiment(const std::string& reading, const std::string& optimizer,
                                                   const nlohmann::json& parameters) const {
  FittingExperiment e = experiment;
  e.samples = fitting_reading(reading, "sensitivity.readings");
  e.learner.optimizer = optimizer;
  e.learner.optimizer_parameters = parameters;
  e.learner.max_epochs = max_epochs;
  // Every function is a target: the scratch scenario learns each on a fresh controller.
  e.basis.clear();
  e.targets = function_names();
  e.scratch_basis = false;
  return e;
}

int SensitivityCell::reached_count() const {
  int n = 0;
  for (bool r : reached) n += r;
  return n;
}

double SensitivityCell::median_epochs() const { return median(std::vector<double>(epochs.begin(), epochs.end())); }

bool SensitivityCell::median_censored() const {
  const auto misses = static_cast<int>(reached.size()) - reached_count();
  return 2 * misses >= static_cast<int>(reached.size());
}

nlohmann::json SensitivityCell::to_json() const {
  return {
      {"reading", reading},
      {"optimizer", optimizer},
      {"optimizer_parameters", optimizer_parameters},
      {"function", function},
      {"trials", epochs.size()},
      {"reached", reached_count()},
      {"reached_fraction", double_to_json(static_cast<double>(reached_count()) / static_cast<double>(epochs.size()))},
      {"epochs_median", double_to_json(median_epochs())},
      {"median_censored", median_censored()},
      {"epochs_all", epochs},
      {"reached_all", reached}};
}

nlohmann::json SensitivityResult::to_json() const {
  nlohmann::json cell_list = nlohmann::json::array();
  for (const auto& c : cells) cell_list.push_back(c.to_json());
  const FittingExperiment base = spec.cell_experiment(spec.reading_names().front(), "rbm-es", nlohmann::json::object());
  nlohmann::json experiment = base.to_json();
  for (const char* varying : {"reading", "samples"}) experiment.erase(varying);
  experiment["learner"].erase("optimizer");
  experiment["learner"].erase("optimizer_parameters");
  return {{"settings",
           {{"readings", spec.reading_names()},
            {"variances", spec.variances},
            {"functions", spec.function_names()},
            {"scenario", "scratch"},
            {"trials", spec.trials},
            {"first_seed", spec.first_seed},
            {"seeds", "trial i (1-based) uses seed first_seed + i - 1 in every cell"},
            {"max_epochs", spec.max_epochs},
            {"cma-es", "its defaults (sigma2 does not apply)"},
            {"experiment", experiment}}},
          {"cells", cell_list}};
}

void check_sensitivity_spec(const SensitivitySpec& spec) {
  if (spec.trials < 1) throw ConfigError("sensitivity.trials", std::to_string(spec.trials), "must be >= 1");
  if (spec.threads < 1) throw ConfigError("sensitivity.threads", std::to_string(spec.threads), "must be >= 1");
  if (spec.max_epochs < 1) throw ConfigError("sensitivity.max_epochs", "0", "must be >= 1");
  for (std::size_t i = 0; i < spec.variances.size(); ++i)
    if (!std::isfinite(spec.variances[i]) || spec.variances[i] <= 0)
      throw ConfigError(indexed("sensitivity.variances", i), std::to_string(spec.variances[i]),
                        "must be finite and > 0");
  const std::vector<std::string> readings = spec.reading_names();
  require_distinct(readings, "sensitivity.readings");
  require_distinct(spec.function_names(), "sensitivity.functions");
  if (!spec.resume.empty() && spec.resume.size() != spec.unit_count())
    throw ConfigError("sensitivity.resume", std::to_string(spec.resume.size()) + " units",
                      "must list " + std::to_string(spec.unit_count()));
  // Every row's experiment once (readings, functions, parameters): bad settings stop the table before any work.
  for (const auto& reading : readings)
    for (const auto& [optimizer, parameters] : spec.optimizers())
      spec.cell_experiment(reading, optimizer, parameters).validate();
}

nlohmann::json run_sensitivity_unit(const nlohmann::json& unit) {
  const FittingExperiment experiment = FittingExperiment::from_json(unit.at("experiment"));
  SerialEvaluator evaluator;
  const ScenarioResult trial = fit_scratch(experiment, evaluator, unit.at("seed").get<std::uint64_t>());
  nlohmann::json tasks = nlohmann::json::array();
  for (const auto& t : trial.tasks)
    tasks.push_back({{"function", t.name}, {"epochs", t.epochs}, {"reached", t.reached_threshold}});
  return {{"tasks", tasks}};
}

std::vector<std::optional<nlohmann::json>> read_sensitivity_checkpoint(const SensitivitySpec& spec,
                                                                       const nlohmann::json& state) {
  const nlohmann::json& list = state.at("units");
  if (!list.is_array() || list.size() != spec.unit_count())
    throw StateError("'units' must list " + std::to_string(spec.unit_count()) + " units of the sensitivity table");
  std::vector<std::optional<nlohmann::json>> resume;
  for (const auto& unit : list) {
    if (!unit.is_null() && unit.at("tasks").size() != spec.function_names().size())
      throw StateError("a unit of the sensitivity table must list " + std::to_string(spec.function_names().size()) +
                       " functions");
    resume.push_back(unit.is_null() ? std::nullopt : std::optional<nlohmann::json>(unit));
  }
  return resume;
}

SensitivityResult sensitivity_study(const SensitivitySpec& spec, const SensitivityCallbacks& callbacks,
                                    UnitExecutor* executor) {
  check_sensitivity_spec(spec);
  const auto start = std::chrono::steady_clock::now();
  SensitivityResult result;
  result.spec = spec;
  result.spec.resume.clear();
  const std::vector<std::string> functions = spec.function_names();
  // One unit per row (reading, optimiser) and trial: a scratch trial over every function. The cells of a row are
  // its functions, consecutive in result.cells.
  std::vector<nlohmann::json> units;
  std::vector<std::size_t> first_cell;  // per unit, its row's first cell
  for (const auto& reading : spec.reading_names())
    for (const auto& [optimizer, parameters] : spec.optimizers()) {
      const nlohmann::json experiment = spec.cell_experiment(reading, optimizer, parameters).to_json();
      const std::size_t row = result.cells.size();
      for (const auto& f : functions)
        result.cells.push_back({reading, optimizer, parameters, f,
                                std::vector<std::uint64_t>(static_cast<std::size_t>(spec.trials), 0),
                                std::vector<bool>(static_cast<std::size_t>(spec.trials), false)});
      for (int i = 0; i < spec.trials; ++i) {
        units.push_back({{"kind", "fit-sensitivity-trial"},
                         {"experiment", experiment},
                         {"seed", spec.first_seed + static_cast<std::uint64_t>(i)},
                         {"trial", i}});
        first_cell.push_back(row);
      }
    }
  // A unit's result into its row's cells.
  const auto record = [&](std::size_t k, const nlohmann::json& unit_result) {
    const auto trial = units[k].at("trial").get<std::size_t>();
    const nlohmann::json& tasks = unit_result.at("tasks");
    for (std::size_t f = 0; f < functions.size(); ++f) {
      SensitivityCell& cell = result.cells.at(first_cell[k] + f);
      cell.epochs.at(trial) = tasks.at(f).at("epochs").get<std::uint64_t>();
      cell.reached.at(trial) = tasks.at(f).at("reached").get<bool>();
    }
  };
  // The units finished before come from the resume; the others run, and the state lists every finished one.
  nlohmann::json state = {{"units", nlohmann::json::array()}};
  std::vector<nlohmann::json> to_run;
  std::vector<std::size_t> index;  // per unit to run, its place in units
  for (std::size_t k = 0; k < units.size(); ++k) {
    const bool done = !spec.resume.empty() && spec.resume[k].has_value();
    if (done) record(k, *spec.resume[k]);
    state["units"].push_back(done ? *spec.resume[k] : nlohmann::json());
    if (done) continue;
    to_run.push_back(units[k]);
    index.push_back(k);
  }
  std::string failure;
  std::size_t ended = 0;
  ThreadUnitExecutor threads(run_sensitivity_unit, spec.threads);
  (executor ? *executor : threads).run(to_run, [&](std::size_t u, UnitOutcome& outcome) {
    const std::size_t k = index[u];
    if (!outcome.error.empty() && failure.empty())
      failure =
          "sensitivity unit " + std::to_string(k + 1) + " (seed " + units[k].at("seed").dump() + "): " + outcome.error;
    if (!outcome.error.empty() || outcome.interrupted) return;
    record(k, outcome.result);
    if (callbacks.checkpoint) {
      state["units"][k] = outcome.result;
      callbacks.checkpoint(state);
    }
    if (callbacks.progress)
      callbacks.progress("sensitivity: " + std::to_string(++ended) + "/" + std::to_string(to_run.size()) + " trials");
  });
  if (stop_requested()) throw Interrupted("stopped on request");
  if (!failure.empty()) throw EvaluationError(0, failure);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace compctl
