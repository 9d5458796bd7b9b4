// compctl fit: the paper's first experiment (incremental learning of periodic functions), both
// scenarios over N trials, with its results file, CSV, summary table and figures.
#include <atomic>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/statistics.hpp>
#include <compctl/tasks/function_fitting.hpp>
#include <compctl/tasks/monolithic_baselines.hpp>

#include <compctl/studies/output.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "fit_figures.hpp"
#include "flags.hpp"
#include "progress.hpp"

namespace compctl::cli {
namespace {

// The fit command's checkpoint state: every trial's TrialState (null before it starts), per scenario, in the
// order of seeds: {"scenarios": {"pretrained": [...], "scratch": [...]}}. Worker threads report their trial's
// state; each report rewrites the whole file. Each trial is kept as JSON text, serialised once per report by
// the reporting thread, so that a write joins texts instead of dumping every trial again.
class FitCheckpointState {
 public:
  FitCheckpointState(CheckpointSession& session, const std::vector<std::string>& scenarios, std::size_t trials)
      : session_(session) {
    for (const auto& s : scenarios) trials_[s] = std::vector<std::string>(trials, "null");
  }

  /// Reads the checkpoint's state; returns the trial states per scenario for fit_trials().
  std::map<std::string, std::vector<std::optional<TrialState>>> restore() {
    std::map<std::string, std::vector<std::optional<TrialState>>> resume;
    session_.checkpoint().restore([&](const nlohmann::json& state) {
      const nlohmann::json& saved = state.at("scenarios");
      for (auto& [scenario, rows] : trials_) {
        const nlohmann::json& list = saved.at(scenario);
        if (!list.is_array() || list.size() != rows.size())
          throw StateError("'scenarios." + scenario + "' must list " + std::to_string(rows.size()) + " trials");
        auto& states = resume[scenario];
        for (std::size_t k = 0; k < rows.size(); ++k) {
          rows[k] = list[k].dump();
          states.push_back(list[k].is_null() ? std::nullopt
                                             : std::optional<TrialState>(TrialState::from_json(list[k])));
        }
      }
    });
    return resume;
  }

  /// Records trial k of scenario and writes the whole state. Thread-safe.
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
    session_.write_text(state);
  }

 private:
  CheckpointSession& session_;
  std::mutex mutex_;
  std::map<std::string, std::vector<std::string>> trials_;
};

struct FitCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;

  static nlohmann::json run(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
    // Trials give the same bits on any thread count, so the threads may change on resume.
    CheckpointSession session(checkpoint, "fit", given, {"out", "threads"});
    const Settings& settings = session.settings();
    // The experiment: the paper's settings, then the "fitting" object, then the flags.
    nlohmann::json experiment_json = settings.object("fitting");
    nlohmann::json learner = experiment_json.value("learner", nlohmann::json::object());
    learner["optimizer"] = settings.text("optimizer", learner.value("optimizer", std::string("rbm-es")));
    if (settings.has("optimizer_params")) learner["optimizer_parameters"] = settings.object("optimizer_params");
    if (settings.has("threshold")) learner["threshold"] = settings.number("threshold", 0.9);
    if (settings.has("max_epochs")) learner["max_epochs"] = settings.integer("max_epochs", 20000, 1, INT64_MAX);
    experiment_json["learner"] = learner;
    const FittingExperiment experiment = FittingExperiment::from_json(experiment_json);
    const FunctionFitting objective = experiment.objective();

    const auto trials = static_cast<int>(settings.integer("trials", 25, 1, 100000));
    const auto first_seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
    const auto threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
    const auto baselines = settings.integer("baselines", 0, 0, trials);
    const std::vector<std::string> scenarios = settings.names("scenarios", "scratch,pretrained");
    for (const auto& s : scenarios)
      if (s != "scratch" && s != "pretrained")
        throw ConfigError(settings.source("scenarios"), "'" + s + "'", "must be scratch or pretrained");
    const std::string out = settings.text("out", "results/fit");
    session.begin({{"experiment", experiment.to_json()},
                   {"trials", trials},
                   {"first_seed", first_seed},
                   {"scenarios", scenarios},
                   {"baselines", baselines}});
    FitCheckpointState checkpoint_state(session, scenarios, static_cast<std::size_t>(trials));
    std::map<std::string, std::vector<std::optional<TrialState>>> resume;
    if (session.resuming()) resume = checkpoint_state.restore();
    prepare_output_folder(out);

    std::vector<std::uint64_t> seeds;
    for (int i = 0; i < trials; ++i) seeds.push_back(first_seed + static_cast<std::uint64_t>(i));
    Progress progress(quiet);
    // What the resume starts from: finished tasks, and epochs done of the tasks under way, over all trials.
    std::size_t resumed_tasks = 0;
    std::uint64_t resumed_epochs = 0;
    for (const auto& [scenario, states] : resume)
      for (const auto& s : states)
        if (s) {
          resumed_tasks += s->done.tasks.size();
          if (s->current) resumed_epochs += s->current->run.generations;
        }
    std::vector<ScenarioResult> results;
    for (const auto& scenario : scenarios) {
      std::mutex mutex;
      std::atomic<std::uint64_t> epochs{0};
      const TrialCallback callback = [&](std::uint64_t seed, std::size_t, std::size_t task, const GenerationRecord& r,
                                         const Optimizer&) {
        const std::uint64_t total = ++epochs;
        if (total % 64 == 0) {
          std::lock_guard lock(mutex);
          progress.update("fit " + scenario + ": " + std::to_string(total) + " epochs in all; seed " +
                          std::to_string(seed) + " on " + objective.task_name(task) + ", error " +
                          short_number(r.best_fitness));
        }
        return true;
      };
      TrialsCheckpointing checkpointing;
      if (session.active()) {
        checkpointing.resume = std::move(resume[scenario]);
        checkpointing.save_every = session.checkpoint().every();
        checkpointing.save = [&](std::size_t k, const TrialState& trial) { checkpoint_state.save(scenario, k, trial); };
      }
      const auto start = std::chrono::steady_clock::now();
      std::vector<ScenarioResult> batch = fit_trials(experiment, scenario, seeds, threads, callback, checkpointing);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      progress.line("fit " + scenario + ": " + std::to_string(trials) + " trials in " + short_number(seconds) + " s");
      for (auto& r : batch) results.push_back(std::move(r));
    }

    nlohmann::json report = fitting_results_json(experiment, results);
    report["command"] = "fit";
    report["build"] = build_info();
    report["settings"] = {
        {"trials", trials},   {"first_seed", first_seed}, {"seeds", "trial i (1-based) uses seed first_seed + i - 1"},
        {"threads", threads}, {"scenarios", scenarios},   {"baselines", baselines}};

    if (baselines > 0)
      report["forgetting"] = run_baselines(experiment, objective, results, seeds, baselines, threads, progress);

    write_output(out, "fit.json", report.dump(1) + "\n");
    write_output(out, "fit.csv", trials_csv(results));
    const std::string table = summary_table(results, experiment);
    write_output(out, "summary.txt", table);
    write_fit_figures(out, objective, results, report);
    std::printf("%s\nwritten %s/fit.json, fit.csv, summary.txt and figures\n", table.c_str(), out.c_str());
    if (session.active()) std::printf("checkpoint %s\n", session.describe().c_str());
    if (session.resuming())
      std::printf("resumed with %zu finished tasks and %llu epochs of tasks under way\n", resumed_tasks,
                  static_cast<unsigned long long>(resumed_epochs));
    return report;
  }

  // The monolithic baselines on the first `count` seeds, against the pretrained compositional controller of
  // the same seed: the forgetting table.
  static nlohmann::json run_baselines(const FittingExperiment& experiment, const FunctionFitting& objective,
                                      const std::vector<ScenarioResult>& results,
                                      const std::vector<std::uint64_t>& seeds, std::int64_t count, int threads,
                                      Progress& progress) {
    MonolithicSettings settings;
    settings.learner = experiment.learner;
    nlohmann::json tables = nlohmann::json::array();
    OpenMpEvaluator evaluator(threads);
    for (std::int64_t i = 0; i < count; ++i) {
      const std::uint64_t seed = seeds[static_cast<std::size_t>(i)];
      const ScenarioResult* pretrained = nullptr;
      for (const auto& r : results)
        if (r.scenario == "pretrained" && r.seed == seed) pretrained = &r;
      if (!pretrained) throw ConfigError("--baselines", std::to_string(count), "needs the pretrained scenario");
      const LearnerCallback callback = [&](std::size_t, std::size_t task, const GenerationRecord& r, const Optimizer&) {
        progress.update("baselines seed " + std::to_string(seed) + ": task " + std::to_string(task) + ", epoch " +
                        std::to_string(r.generation) + ", error " + short_number(r.best_fitness));
        return true;
      };
      const SequentialBaselineResult sequential =
          train_sequential_baseline(objective, settings, evaluator, seed, callback);
      const SelectorBaselineResult selector = train_selector_baseline(objective, settings, evaluator, seed, callback);
      nlohmann::json table =
          forgetting_table(objective, pretrained->controllers.front(), pretrained->tasks, sequential, selector)
              .to_json();
      table["seed"] = seed;
      table["settings"] = settings.to_json();
      tables.push_back(table);
      progress.line("baselines seed " + std::to_string(seed) + " done");
    }
    return tables;
  }

  static std::string trials_csv(const std::vector<ScenarioResult>& results) {
    std::ostringstream csv;
    csv << "scenario,seed,row,function,epochs,evaluations,error,reached_threshold,stop_reason\n";
    for (const auto& r : results)
      for (const auto& t : r.tasks) {
        char line[256];
        std::snprintf(line, sizeof line, "%s,%llu,%zu,%s,%llu,%llu,%.17g,%s,%s\n", r.scenario.c_str(),
                      static_cast<unsigned long long>(r.seed), t.row, t.name.c_str(),
                      static_cast<unsigned long long>(t.epochs), static_cast<unsigned long long>(t.evaluations),
                      t.error, t.reached_threshold ? "true" : "false", std::string(stop_name(t.stop_reason)).c_str());
        csv << line;
      }
    return csv.str();
  }

  static std::string summary_table(const std::vector<ScenarioResult>& results, const FittingExperiment& experiment) {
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
        for (const auto& r : results) {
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
};

}  // namespace

nlohmann::json run_fit(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
  return FitCommand::run(given, checkpoint, quiet);
}

void add_fit_command(CLI::App& app) {
  auto state = std::make_shared<FitCommand>();
  CLI::App* command = app.add_subcommand(
      "fit", "the paper's experiment 1: incremental learning of periodic functions; writes DIR/fit.json, CSV, figures");
  Flags& f = state->flags;
  f.add(*command, "trials", FlagType::integer, "trials per scenario, seeds seed .. seed + trials - 1 (default 25)");
  f.add(*command, "seed", FlagType::integer, "first trial seed (default 1)");
  f.add(*command, "optimizer", FlagType::text, "optimiser for every task (default rbm-es)");
  f.add(*command, "optimizer-params", FlagType::json, "the optimiser's parameters as a JSON object");
  f.add(*command, "threshold", FlagType::number, "error threshold that ends a task (default 0.9, the paper's)");
  f.add(*command, "max-epochs", FlagType::integer, "epoch (generation) limit per task (default 20000, the paper's)");
  f.add(*command, "threads", FlagType::integer, "trials run in parallel on this many threads (default 2)");
  f.add(*command, "scenarios", FlagType::text, "scratch,pretrained (default both)");
  f.add(*command, "baselines", FlagType::integer,
        "train the monolithic baselines for the first N seeds and write the forgetting table (default 0)");
  f.add(*command, "fitting", FlagType::json,
        "every experiment setting as a JSON object (network, samples, tau, learner, basis, targets)");
  f.add(*command, "out", FlagType::text, "results folder (default results/fit)");
  add_config_flag(*command, f);
  add_checkpoint_flags(*command, state->checkpoint, 1000, "epochs of each trial's task under way");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { run_fit(state->flags.settings(), state->checkpoint, state->quiet); });
}

}  // namespace compctl::cli
