#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/statistics.hpp>
#include <compctl/optimizers/registry.hpp>

#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "gnuplot.hpp"
#include "output.hpp"
#include "problem.hpp"
#include "progress.hpp"

namespace compctl::cli {
namespace {

struct TrialRecord {
  std::string optimizer;
  int trial = 0;
  std::uint64_t seed = 0;
  RunResult result;
};

struct Summary {
  std::string optimizer;
  int trials = 0;
  int successes = 0;
  double evals_q1 = 0, evals_median = 0, evals_q3 = 0;  // over successful trials
  double best_median = 0;
  double seconds_median = 0;

  nlohmann::json to_json(bool has_target) const {
    return {{"optimizer", optimizer},
            {"trials", trials},
            {"successes", has_target ? nlohmann::json(successes) : nlohmann::json()},
            {"success_rate", has_target ? nlohmann::json(static_cast<double>(successes) / trials) : nlohmann::json()},
            {"evaluations_to_target",
             {{"q1", double_to_json(evals_q1)}, {"median", double_to_json(evals_median)}, {"q3", double_to_json(evals_q3)}}},
            {"best_fitness_median", double_to_json(best_median)},
            {"seconds_median", seconds_median}};
  }
};

Summary summarise(const std::string& optimizer, const std::vector<TrialRecord>& records) {
  Summary s;
  s.optimizer = optimizer;
  std::vector<double> evals, best, seconds;
  for (const auto& r : records) {
    if (r.optimizer != optimizer) continue;
    ++s.trials;
    if (r.result.evaluations_to_target) {
      ++s.successes;
      evals.push_back(static_cast<double>(*r.result.evaluations_to_target));
    }
    best.push_back(r.result.best.fitness);
    seconds.push_back(r.result.seconds);
  }
  s.evals_q1 = quantile(evals, 0.25);
  s.evals_median = median(evals);
  s.evals_q3 = quantile(evals, 0.75);
  s.best_median = median(best);
  s.seconds_median = median(seconds);
  return s;
}

std::string summary_table(const std::vector<Summary>& rows, bool has_target) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-22s %9s %10s %10s %10s %12s %9s\n", "optimizer", "success", "evals q1",
                "median", "q3", "median best", "median s");
  out << line;
  for (const auto& s : rows) {
    const std::string success =
        has_target ? std::to_string(s.successes) + "/" + std::to_string(s.trials) : std::string("-");
    std::snprintf(line, sizeof line, "%-22s %9s %10s %10s %10s %12s %9.3f\n", s.optimizer.c_str(), success.c_str(),
                  short_number(s.evals_q1).c_str(), short_number(s.evals_median).c_str(),
                  short_number(s.evals_q3).c_str(), short_number(s.best_median).c_str(), s.seconds_median);
    out << line;
  }
  return out.str();
}

// Box plots per optimiser: the best fitness of every trial, and the evaluations to target of the
// successful ones.
void write_distribution_figure(const std::string& out, const std::vector<std::string>& names,
                               const std::vector<TrialRecord>& records, const std::string& task) {
  std::ostringstream data;
  data << "# optimizer_index best_fitness evaluations_to_target(NaN if not reached)\n";
  for (const auto& r : records) {
    const auto index = std::find(names.begin(), names.end(), r.optimizer) - names.begin();
    char line[256];
    std::snprintf(line, sizeof line, "%ld %.17g %s\n", static_cast<long>(index), std::max(r.result.best.fitness, 1e-300),
                  r.result.evaluations_to_target ? std::to_string(*r.result.evaluations_to_target).c_str() : "NaN");
    data << line;
  }
  write_output(out, "compare_trials.dat", data.str());
  std::string xtics;
  for (std::size_t i = 0; i < names.size(); ++i)
    xtics += (i ? ", " : "") + std::string("\"") + names[i] + "\" " + std::to_string(i);
  const std::string common = "set termoption noenhanced\nset style fill solid 0.3\nset style data boxplot\nset xtics (" + xtics +
                             ") rotate by -30\nset xrange [-0.6:" + std::to_string(names.size() - 0.4) +
                             "]\nunset key\nset grid ytics\n";
  // gnuplot's boxplot fails on a box without data, so each panel draws only the optimisers that have some:
  // every optimiser has a best fitness, only those that reached the target have evaluations to it.
  std::string reached;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const bool any = std::any_of(records.begin(), records.end(), [&](const TrialRecord& r) {
      return r.optimizer == names[i] && r.result.evaluations_to_target.has_value();
    });
    if (any) reached += (reached.empty() ? "" : " ") + std::to_string(i);
  }
  auto panel = [&](const std::string& column, const std::string& indices) {
    return "plot for [i in \"" + indices + "\"] 'compare_trials.dat' using (int(i)):($1==int(i) ? $" + column +
           " : NaN):(0.5) lc int(i)+1, '' using 1:" + column + " with points pt 7 ps 0.5 lc rgb 'black'\n";
  };
  std::string all;
  for (std::size_t i = 0; i < names.size(); ++i) all += (i ? " " : "") + std::to_string(i);
  const std::string evaluations_panel =
      reached.empty() ? "set label 1 'no trial reached the target' at graph 0.5, graph 0.5 center\nset yrange [0:1]\n"
                        "plot NaN notitle\n"
                      : panel("3", reached);
  const std::string script = "set multiplot layout 1,2 title 'compare on " + task + "'\n" + common +
                             "set logscale y\nset format y '10^{%L}'\nset title 'best fitness per trial'\n" +
                             panel("2", all) +
                             "unset logscale y\nset format y '%g'\nset title 'evaluations to target (successful trials)'\n" +
                             evaluations_panel + "unset multiplot\n";
  render_figure(out, "compare", script, 1100, 500);
}

struct CompareCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;

  void run() const {
    Settings given = flags.settings();
    given.reject_unknown({"task", "dim", "task_settings", "optimizers", "optimizer_params", "trials", "seed",
                          "threads", "evaluator", "max_evals", "max_generations", "target", "max_seconds", "out"});
    CheckpointSession session(checkpoint, "compare", given, {"out", "threads", "evaluator"});
    const Settings& settings = session.settings();
    const std::unique_ptr<Task> task = resolve_task(settings);
    const std::unique_ptr<Evaluator> evaluator = resolve_evaluator(settings);
    Budget budget = resolve_budget(settings, 10000 * static_cast<std::uint64_t>(task->dimension()));
    // Success means reaching the known optimum to 1e-8 unless a target is given.
    if (!budget.target && task->known_optimum()) budget.target = *task->known_optimum() + 1e-8;
    budget.validate();
    const auto trials = static_cast<int>(settings.integer("trials", 11, 1, 100000));
    const auto first_seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
    const std::vector<std::string> names = settings.list("optimizers", "cma-es");
    // Build each optimiser once up front so that an unknown name or bad parameter fails before any run.
    nlohmann::json parameters = nlohmann::json::object();
    for (const auto& name : names)
      parameters[name] = make_optimizer(name, task->search_space(), optimizer_parameters(settings, name, true), first_seed)->parameters();
    const std::string out = settings.text("out", "");
    session.begin({{"task", task->describe()},
                   {"optimizers", names},
                   {"optimizer_parameters", parameters},
                   {"trials", trials},
                   {"first_seed", first_seed},
                   {"budget", budget.to_json()}});

    // The checkpoint's state: the finished runs, in order, and the run under way.
    std::vector<TrialRecord> records;
    nlohmann::json done = nlohmann::json::array();
    nlohmann::json current;
    std::uint64_t resumed_generation = 0;
    if (session.resuming())
      session.checkpoint().restore([&](const nlohmann::json& state) {
        for (const auto& j : state.at("done")) {
          const std::size_t i = records.size();
          const std::string expected = names.at(i / static_cast<std::size_t>(trials));
          TrialRecord r{j.at("optimizer").get<std::string>(), j.at("trial").get<int>(),
                        j.at("seed").get<std::uint64_t>(), RunResult::from_json(j.at("result"))};
          if (r.optimizer != expected || r.trial != static_cast<int>(i % static_cast<std::size_t>(trials)))
            throw StateError("finished run " + std::to_string(i) + " is " + r.optimizer + " trial " +
                             std::to_string(r.trial) + ", expected " + expected + " trial " +
                             std::to_string(i % static_cast<std::size_t>(trials)));
          records.push_back(std::move(r));
          done.push_back(j);
        }
        current = state.at("current");
        if (!current.is_null()) resumed_generation = current.at("state").at("run").at("generations").get<std::uint64_t>();
      });
    if (!out.empty()) prepare_output_folder(out);

    Progress progress(quiet);
    const std::size_t resumed_runs = records.size();
    for (std::size_t n = 0; n < names.size(); ++n) {
      const std::string& name = names[n];
      for (int trial = 0; trial < trials; ++trial) {
        // Runs go in the order optimiser, then trial; those the checkpoint holds are done.
        if (n * static_cast<std::size_t>(trials) + static_cast<std::size_t>(trial) < resumed_runs) continue;
        const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(trial);
        const std::unique_ptr<Optimizer> optimizer =
            make_optimizer(name, task->search_space(), optimizer_parameters(settings, name, true), seed);
        RunOptions options;
        options.budget = budget;
        options.seed = seed;
        options.record_history = false;
        if (!current.is_null())
          session.checkpoint().restore([&](const nlohmann::json&) {
            if (current.at("optimizer") != name || current.at("trial") != trial)
              throw StateError("the run under way is " + current.at("optimizer").dump() + " trial " +
                               current.at("trial").dump() + ", expected " + name + " trial " + std::to_string(trial));
            options.resume = restore_run_state(current.at("state"), *optimizer);
          });
        current = nullptr;
        const nlohmann::json run_key = {{"optimizer", name}, {"trial", trial}, {"seed", seed}};
        options.state_callbacks.push_back([&](const RunResult& so_far, const Optimizer& o) {
          if (!session.due(so_far.generations)) return;
          nlohmann::json under_way = run_key;
          under_way["state"] = run_state_json(so_far, o);
          session.write({{"done", done}, {"current", under_way}});
        });
        const std::string label = name + " trial " + std::to_string(trial + 1) + "/" + std::to_string(trials);
        options.callbacks.push_back([&](const GenerationRecord& r, const Optimizer&) {
          progress.update(label + ": " + std::to_string(r.evaluations) + " evaluations, best " + short_number(r.best_fitness));
          return true;
        });
        records.push_back({name, trial, seed, compctl::run(*optimizer, *task, *evaluator, options)});
        const RunResult& r = records.back().result;
        if (session.active()) {
          nlohmann::json finished = run_key;
          finished["result"] = r.to_json();
          done.push_back(finished);
          session.write({{"done", done}, {"current", nullptr}});
        }
        progress.update(label + ": best " + short_number(r.best.fitness) + " after " + std::to_string(r.evaluations) +
                        " evaluations (" + std::string(stop_name(r.stop_reason)) + ")");
      }
    }
    progress.line("compare: " + std::to_string(records.size()) + " runs done");

    std::vector<Summary> summaries;
    for (const auto& name : names) summaries.push_back(summarise(name, records));
    const bool has_target = budget.target.has_value();
    const std::string table = summary_table(summaries, has_target);

    if (!out.empty()) {
      nlohmann::json runs = nlohmann::json::array(), summary = nlohmann::json::array();
      std::ostringstream trials_csv, summary_csv;
      trials_csv << "optimizer,trial,seed,best_fitness,evaluations,evaluations_to_target,success,stop_reason,seconds\n";
      for (const auto& r : records) {
        const auto& res = r.result;
        runs.push_back({{"optimizer", r.optimizer},
                        {"trial", r.trial + 1},
                        {"seed", r.seed},
                        {"best_fitness", double_to_json(res.best.fitness)},
                        {"best_genotype", vector_to_json(res.best.x)},
                        {"evaluations", res.evaluations},
                        {"evaluations_to_target", res.evaluations_to_target ? nlohmann::json(*res.evaluations_to_target) : nlohmann::json()},
                        {"success", has_target ? nlohmann::json(res.evaluations_to_target.has_value()) : nlohmann::json()},
                        {"stop_reason", stop_name(res.stop_reason)},
                        {"non_finite", res.non_finite},
                        {"seconds", res.seconds}});
        char line[512];
        std::snprintf(line, sizeof line, "%s,%d,%llu,%.17g,%llu,%s,%s,%s,%.6f\n", r.optimizer.c_str(), r.trial + 1,
                      static_cast<unsigned long long>(r.seed), res.best.fitness,
                      static_cast<unsigned long long>(res.evaluations),
                      res.evaluations_to_target ? std::to_string(*res.evaluations_to_target).c_str() : "",
                      has_target ? (res.evaluations_to_target ? "true" : "false") : "",
                      std::string(stop_name(res.stop_reason)).c_str(), res.seconds);
        trials_csv << line;
      }
      summary_csv << "optimizer,trials,successes,success_rate,evals_q1,evals_median,evals_q3,best_fitness_median,seconds_median\n";
      for (const auto& s : summaries) {
        summary.push_back(s.to_json(has_target));
        char line[512];
        std::snprintf(line, sizeof line, "%s,%d,%d,%.6g,%.10g,%.10g,%.10g,%.10g,%.6f\n", s.optimizer.c_str(), s.trials,
                      s.successes, static_cast<double>(s.successes) / s.trials, s.evals_q1, s.evals_median, s.evals_q3,
                      s.best_median, s.seconds_median);
        summary_csv << line;
      }
      const nlohmann::json report = {{"command", "compare"},
                                     {"build", build_info()},
                                     {"settings",
                                      {{"task", task->describe()},
                                       {"optimizers", names},
                                       {"optimizer_parameters", parameters},
                                       {"trials", trials},
                                       {"seeds", {{"first", first_seed}, {"rule", "trial i (1-based) uses seed first + i - 1"}}},
                                       {"evaluator", evaluator->describe()},
                                       {"budget", budget.to_json()},
                                       {"success", "best fitness <= budget.target; evaluation quartiles over successful trials"}}},
                                     {"summary", summary},
                                     {"runs", runs}};
      write_output(out, "compare.json", report.dump(1) + "\n");
      write_output(out, "compare.csv", summary_csv.str());
      write_output(out, "trials.csv", trials_csv.str());
      write_distribution_figure(out, names, records, task->name());
    }
    std::printf("%s on %s (dimension %lld), %d trials, target %s, budget %llu evaluations\n\n%s", "compare",
                task->name().c_str(), static_cast<long long>(task->dimension()), trials,
                has_target ? short_number(*budget.target).c_str() : "none",
                static_cast<unsigned long long>(budget.max_evaluations), table.c_str());
    if (!out.empty()) std::printf("\nwritten %s/compare.json, compare.csv, trials.csv\n", out.c_str());
    if (session.active()) std::printf("checkpoint %s\n", session.describe().c_str());
    if (session.resuming())
      std::printf("resumed after %zu finished runs, at generation %llu of the run under way\n", resumed_runs,
                  static_cast<unsigned long long>(resumed_generation));
  }
};

}  // namespace

void add_compare_command(CLI::App& app) {
  auto state = std::make_shared<CompareCommand>();
  CLI::App* command = app.add_subcommand("compare", "run several optimisers on the same task and seeds; writes DIR/compare.json and CSVs");
  add_problem_flags(*command, state->flags);
  state->flags.add(*command, "optimizers", "comma-separated optimiser names, default cma-es");
  state->flags.add(*command, "optimizer-params", "parameters per optimiser as a JSON object keyed by name, e.g. '{\"cma-es\":{\"popsize\":20}}'");
  state->flags.add(*command, "trials", "trials per optimiser (seeds seed .. seed + trials - 1), default 11");
  add_config_flag(*command, state->flags);
  add_checkpoint_flags(*command, state->checkpoint, 50, "generations of the run under way");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
