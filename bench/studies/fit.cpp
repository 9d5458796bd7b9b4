#include "fit.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/names.hpp>
#include <compctl/core/statistics.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/core/units.hpp>
#include <compctl/tasks/experiments/fitting_results.hpp>
#include <compctl/tasks/experiments/fitting_trials.hpp>
#include <compctl/tasks/fitting_reading.hpp>
#include <cstdio>
#include <mutex>
#include <sstream>

#include "fit_figures.hpp"
#include "format.hpp"
#include "output.hpp"

namespace compctl {
namespace {

// The checkpoint state: every trial's TrialState (null before it starts), per scenario, in the order of seeds:
// {"scenarios": {"pretrained": [...], "scratch": [...]}}. Worker threads report their trial's state; each report
// gives the whole state. Each trial is kept as JSON text, serialised once per report by the reporting thread, so
// that a report joins texts instead of dumping every trial again.
class CheckpointText {
 public:
  CheckpointText(const FitSpec& spec, std::function<void(const std::string&)> write) : write_(std::move(write)) {
    for (const auto& s : spec.scenarios) {
      auto& rows = trials_[s] = std::vector<std::string>(static_cast<std::size_t>(spec.trials), "null");
      const auto resumed = spec.resume.find(s);
      if (resumed == spec.resume.end()) continue;
      for (std::size_t k = 0; k < rows.size() && k < resumed->second.size(); ++k)
        if (resumed->second[k]) rows[k] = resumed->second[k]->to_json().dump();
    }
  }

  // Records trial k of scenario and writes the whole state; the lock keeps the last write the newest state.
  void save(const std::string& scenario, std::size_t k, const TrialState& trial) {
    std::string text = trial.to_json().dump();
    std::lock_guard lock(mutex_);
    trials_.at(scenario).at(k) = std::move(text);
    std::string state = "{\"scenarios\":{";
    for (const auto& [name, rows] : trials_) {
      if (state.back() != '{') state += ',';
      state += nlohmann::json(name).dump() + ":[";
      for (std::size_t i = 0; i < rows.size(); ++i) state += (i ? "," : "") + rows[i];
      state += ']';
    }
    state += "}}";
    write_(state);
  }

 private:
  std::function<void(const std::string&)> write_;
  std::mutex mutex_;
  std::map<std::string, std::vector<std::string>> trials_;
};

std::vector<std::uint64_t> seeds_of(const FitSpec& spec) {
  std::vector<std::uint64_t> seeds;
  for (int i = 0; i < spec.trials; ++i) seeds.push_back(spec.first_seed + static_cast<std::uint64_t>(i));
  return seeds;
}

// One scenario over every seed, with its progress line and checkpoints.
std::vector<ScenarioResult> run_scenario(const FitSpec& spec, const std::string& scenario,
                                         const FunctionFitting& objective, const FitCallbacks& callbacks,
                                         CheckpointText& checkpoint) {
  std::mutex mutex;
  std::atomic<std::uint64_t> epochs{0};
  const TrialCallback callback = [&](std::uint64_t seed, std::size_t, std::size_t task, const GenerationRecord& r,
                                     const Optimizer&) {
    const std::uint64_t total = ++epochs;
    if (total % 64 == 0 && callbacks.progress) {
      std::lock_guard lock(mutex);
      callbacks.progress("fit " + scenario + ": " + std::to_string(total) + " epochs in all; seed " +
                         std::to_string(seed) + " on " + objective.task_name(task) + ", error " +
                         short_number(r.best_fitness));
    }
    return true;
  };
  TrialsCheckpointing checkpointing;
  if (callbacks.checkpoint) {
    if (const auto resumed = spec.resume.find(scenario); resumed != spec.resume.end())
      checkpointing.resume = resumed->second;
    checkpointing.save_every = spec.save_every;
    checkpointing.save = [&](std::size_t k, const TrialState& trial) { checkpoint.save(scenario, k, trial); };
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<ScenarioResult> batch =
      fit_trials(spec.experiment, scenario, seeds_of(spec), spec.threads, callback, checkpointing);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  tell(callbacks.line,
       "fit " + scenario + ": " + std::to_string(spec.trials) + " trials in " + short_number(seconds) + " s");
  return batch;
}

// Every scenario's trials not finished before, one unit each, into results (per scenario, in the order of seeds).
void run_trials_as_units(const FitSpec& spec, UnitExecutor& units, const FitCallbacks& callbacks,
                         CheckpointText& checkpoint, std::map<std::string, std::vector<ScenarioResult>>& results) {
  std::vector<nlohmann::json> list;
  const nlohmann::json experiment = spec.experiment.to_json();
  for (const auto& scenario : spec.scenarios) {
    auto& rows = results[scenario] = std::vector<ScenarioResult>(static_cast<std::size_t>(spec.trials));
    const auto resumed = spec.resume.find(scenario);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const std::optional<TrialState>* state =
          resumed == spec.resume.end() || k >= resumed->second.size() ? nullptr : &resumed->second[k];
      if (state && *state && (*state)->finished) {
        rows[k] = (*state)->done;
        continue;
      }
      list.push_back({{"kind", "fit-trial"},
                      {"experiment", experiment},
                      {"scenario", scenario},
                      {"seed", spec.first_seed + k},
                      {"trial", k},
                      {"resume", state && *state ? (*state)->to_json() : nlohmann::json()}});
    }
  }
  std::string failure;
  std::size_t ended = 0;
  units.run(list, [&](std::size_t u, UnitOutcome& outcome) {
    const std::string scenario = list[u].at("scenario").get<std::string>();
    const auto k = list[u].at("trial").get<std::size_t>();
    if (!outcome.error.empty() && failure.empty())
      failure = "fit " + scenario + " seed " + list[u].at("seed").dump() + ": " + outcome.error;
    if (!outcome.error.empty() || outcome.interrupted) return;
    TrialState state;
    state.done = ScenarioResult::from_json(outcome.result);
    state.finished = true;
    if (callbacks.checkpoint) checkpoint.save(scenario, k, state);
    results[scenario][k] = std::move(state.done);
    tell(callbacks.progress, "fit: " + std::to_string(++ended) + "/" + std::to_string(list.size()) + " trials");
  });
  if (stop_requested()) throw Interrupted("stopped on request");
  if (!failure.empty()) throw EvaluationError(0, failure);
}

// The monolithic baselines on the first spec.baselines seeds, against the pretrained compositional controller of
// the same seed: the forgetting tables.
std::vector<FitForgetting> run_baselines(const FitSpec& spec, const FunctionFitting& objective,
                                         const std::vector<ScenarioResult>& trials, const MonolithicSettings& settings,
                                         const FitCallbacks& callbacks) {
  std::vector<FitForgetting> tables;
  OpenMpEvaluator evaluator(spec.threads);
  for (int i = 0; i < spec.baselines; ++i) {
    const std::uint64_t seed = spec.first_seed + static_cast<std::uint64_t>(i);
    const auto pretrained = std::find_if(trials.begin(), trials.end(), [&](const ScenarioResult& r) {
      return r.scenario == "pretrained" && r.seed == seed;
    });
    const LearnerCallback callback = [&](std::size_t, std::size_t task, const GenerationRecord& r, const Optimizer&) {
      tell(callbacks.progress, "baselines seed " + std::to_string(seed) + ": task " + std::to_string(task) +
                                   ", epoch " + std::to_string(r.generation) + ", error " +
                                   short_number(r.best_fitness));
      return true;
    };
    const SequentialBaselineResult sequential =
        train_sequential_baseline(objective, settings, evaluator, seed, callback);
    const SelectorBaselineResult selector = train_selector_baseline(objective, settings, evaluator, seed, callback);
    tables.push_back(
        {seed, forgetting_table(objective, pretrained->controllers.front(), pretrained->tasks, sequential, selector)});
    tell(callbacks.line, "baselines seed " + std::to_string(seed) + " done");
  }
  return tables;
}

}  // namespace

nlohmann::json with_reading(nlohmann::json experiment, const std::optional<std::string>& reading,
                            const std::string& source) {
  if (!experiment.is_object()) return experiment;  // FittingExperiment::from_json() names the mistake
  if (!reading) {
    if (!experiment.contains("samples") && !experiment.contains("reading")) experiment["reading"] = kDefaultReading;
    return experiment;
  }
  fitting_reading(*reading, source);
  if (experiment.contains("samples")) {
    const std::string named = reading_name(FittingSamples::from_json(experiment["samples"])).value_or("custom");
    if (named != *reading)
      throw ConfigError(source, "'" + *reading + "'",
                        "the experiment's samples are those of reading '" + named + "': give one of the two");
  }
  experiment["reading"] = *reading;
  return experiment;
}

nlohmann::json FitSpec::identity() const {
  return {{"experiment", experiment.to_json()},
          {"trials", trials},
          {"first_seed", first_seed},
          {"scenarios", scenarios},
          {"baselines", baselines}};
}

void check_fit_spec(const FitSpec& spec) {
  spec.experiment.validate();
  if (spec.trials < 1) throw ConfigError("trials", std::to_string(spec.trials), "must be >= 1");
  if (spec.threads < 1) throw ConfigError("threads", std::to_string(spec.threads), "must be >= 1");
  if (spec.scenarios.empty()) throw ConfigError("scenarios", "''", "must name at least one scenario");
  for (const auto& s : spec.scenarios)
    if (s != "scratch" && s != "pretrained")
      throw ConfigError("scenarios", "'" + s + "'", "must be scratch or pretrained");
  require_distinct(spec.scenarios, "scenarios");
  const auto named = [&](const std::string& s) { return std::count(spec.scenarios.begin(), spec.scenarios.end(), s); };
  if (spec.baselines < 0 || spec.baselines > spec.trials)
    throw ConfigError("baselines", std::to_string(spec.baselines),
                      "must be in [0, " + std::to_string(spec.trials) + "] (the trials)");
  if (spec.baselines > 0 && named("pretrained") == 0)
    throw ConfigError("baselines", std::to_string(spec.baselines), "needs the pretrained scenario");
  for (const auto& [scenario, states] : spec.resume) {
    if (named(scenario) == 0) throw ConfigError("resume", scenario, "is not one of the scenarios");
    if (states.size() != static_cast<std::size_t>(spec.trials))
      throw ConfigError("resume." + scenario, std::to_string(states.size()) + " trials",
                        "must list " + std::to_string(spec.trials));
  }
}

FitTrialStates read_fit_checkpoint(const FitSpec& spec, const nlohmann::json& state) {
  FitTrialStates resume;
  const nlohmann::json& saved = state.at("scenarios");
  for (const auto& scenario : spec.scenarios) {
    const nlohmann::json& list = saved.at(scenario);
    if (!list.is_array() || list.size() != static_cast<std::size_t>(spec.trials))
      throw StateError("'scenarios." + scenario + "' must list " + std::to_string(spec.trials) + " trials");
    auto& states = resume[scenario];
    for (const auto& trial : list)
      states.push_back(trial.is_null() ? std::nullopt : std::optional<TrialState>(TrialState::from_json(trial)));
  }
  return resume;
}

nlohmann::json fit_finished_trials(const FitSpec& spec, const std::string& state) {
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& [scenario, states] : read_fit_checkpoint(spec, nlohmann::json::parse(state)))
    for (const auto& trial : states)
      if (trial && trial->finished) trials.push_back(trial->done.to_json());
  return trials;
}

nlohmann::json run_fit_trial_unit(const nlohmann::json& unit) {
  TrialsCheckpointing checkpointing;
  if (!unit.at("resume").is_null()) checkpointing.resume.push_back(TrialState::from_json(unit.at("resume")));
  const std::vector<ScenarioResult> trial =
      fit_trials(FittingExperiment::from_json(unit.at("experiment")), unit.at("scenario").get<std::string>(),
                 {unit.at("seed").get<std::uint64_t>()}, 1, {}, checkpointing);
  return trial.at(0).to_json();
}

FitResult fit_study(const FitSpec& spec, const FitCallbacks& callbacks, UnitExecutor* units) {
  check_fit_spec(spec);
  FitResult result;
  result.spec = spec;
  result.spec.resume.clear();
  const FunctionFitting objective = spec.experiment.objective();
  CheckpointText checkpoint(spec, callbacks.checkpoint);
  std::map<std::string, std::vector<ScenarioResult>> by_scenario;
  if (units) run_trials_as_units(spec, *units, callbacks, checkpoint, by_scenario);
  if (units) result.units = describe_units(*units, 1);  // run_fit_trial_unit: one thread
  for (const auto& scenario : spec.scenarios)
    for (auto& r : units ? by_scenario.at(scenario) : run_scenario(spec, scenario, objective, callbacks, checkpoint))
      result.trials.push_back(std::move(r));
  result.baseline_settings.learner = spec.experiment.learner;
  if (spec.baselines > 0)
    result.forgetting = run_baselines(spec, objective, result.trials, result.baseline_settings, callbacks);
  return result;
}

nlohmann::json FitResult::forgetting_json() const {
  nlohmann::json tables = nlohmann::json::array();
  for (const auto& f : forgetting) {
    nlohmann::json table = f.table.to_json();
    table["seed"] = f.seed;
    table["settings"] = baseline_settings.to_json();
    tables.push_back(table);
  }
  return tables;
}

nlohmann::json FitResult::to_json() const {
  nlohmann::json report = fitting_results_json(spec.experiment, trials);
  report["command"] = "fit";
  report["settings"] = {{"trials", spec.trials},
                        {"first_seed", spec.first_seed},
                        {"seeds", "trial i (1-based) uses seed first_seed + i - 1"},
                        {"threads", spec.threads},
                        {"scenarios", spec.scenarios},
                        {"baselines", spec.baselines}};
  // Only when the trials ran as units (MPI): the files of a run on threads stay as they were.
  if (!units.is_null()) report["settings"]["evaluator"] = units;
  if (spec.baselines > 0) report["forgetting"] = forgetting_json();
  return report;
}

std::string FitResult::trials_csv() const {
  std::ostringstream csv;
  csv << "scenario,seed,row,function,epochs,evaluations,error,reached_threshold,stop_reason\n";
  for (const auto& r : trials)
    for (const auto& t : r.tasks) {
      char line[256];
      std::snprintf(line, sizeof line, "%s,%llu,%zu,%s,%llu,%llu,%.17g,%s,%s\n", r.scenario.c_str(),
                    static_cast<unsigned long long>(r.seed), t.row, t.name.c_str(),
                    static_cast<unsigned long long>(t.epochs), static_cast<unsigned long long>(t.evaluations), t.error,
                    t.reached_threshold ? "true" : "false", std::string(stop_name(t.stop_reason)).c_str());
      csv << line;
    }
  return csv.str();
}

std::string FitResult::summary_table() const {
  const FittingExperiment& experiment = spec.experiment;
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line,
                "epochs to error <= %s (limit %llu), optimiser %s: median [q1, q3], reached/trials\n",
                experiment.learner.threshold ? short_number(*experiment.learner.threshold).c_str() : "-",
                static_cast<unsigned long long>(experiment.learner.max_epochs), experiment.learner.optimizer.c_str());
  out << line;
  std::snprintf(line, sizeof line, "%-10s %-12s %8s %8s %8s %9s %12s\n", "function", "scenario", "median", "q1", "q3",
                "reached", "median error");
  out << line;
  std::vector<std::string> names = experiment.basis;
  names.insert(names.end(), experiment.targets.begin(), experiment.targets.end());
  for (const auto& name : names) {
    for (const std::string scenario : {"scratch", "pretrained"}) {
      std::vector<double> epochs, errors;
      int reached = 0;
      for (const auto& r : trials) {
        if (r.scenario != scenario) continue;
        for (const auto& t : r.tasks) {
          if (t.name != name) continue;
          epochs.push_back(static_cast<double>(t.epochs));
          errors.push_back(t.error);
          reached += t.reached_threshold;
        }
      }
      if (epochs.empty()) continue;
      const std::string frac = std::to_string(reached) + "/" + std::to_string(epochs.size());
      std::snprintf(line, sizeof line, "%-10s %-12s %8s %8s %8s %9s %12s\n", name.c_str(), scenario.c_str(),
                    short_number(median(epochs)).c_str(), short_number(quantile(epochs, 0.25)).c_str(),
                    short_number(quantile(epochs, 0.75)).c_str(), frac.c_str(), short_number(median(errors)).c_str());
      out << line;
    }
  }
  out << "(a trial that missed the threshold counts with the epochs it used, the whole limit)\n";
  return out.str();
}

void write_fit_files(const std::string& dir, const FitResult& result) {
  prepare_output_folder(dir, "dir");
  const nlohmann::json report = result.to_json();
  nlohmann::json file = report;
  file["build"] = build_info();
  write_output(dir, "fit.json", file.dump(1) + "\n");
  write_output(dir, "fit.csv", result.trials_csv());
  write_output(dir, "summary.txt", result.summary_table());
  write_fit_figures(dir, result.spec.experiment.objective(), result.trials, report);
}

}  // namespace compctl
