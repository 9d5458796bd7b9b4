#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/statistics.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/task_family.hpp>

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

// What the comparison measures, from the task family: the success rule and the target it uses.
struct Measure {
  ProblemMeasure kind = ProblemMeasure::fitness;
  // fitness, error: the fitness a run stops at (Budget::target); reward: the reward a run must reach (not a stop).
  std::optional<double> target;

  bool has_target() const { return target.has_value(); }
  bool success(const RunResult& r) const {
    if (kind == ProblemMeasure::reward) return target && -r.best.fitness >= *target;
    return r.evaluations_to_target.has_value();
  }
  // The run loop stops at the generation that reaches the target, so its count is the epochs to it.
  std::optional<std::uint64_t> epochs_to_target(const RunResult& r) const {
    if (kind == ProblemMeasure::reward || !r.evaluations_to_target) return std::nullopt;
    return r.generations;
  }
  std::string success_rule() const {
    switch (kind) {
      case ProblemMeasure::reward:
        return target ? "final best reward >= " + short_number(*target) + " (--target, in reward units)"
                      : "none (no --target): the reward distribution is the measure";
      case ProblemMeasure::error:
        return "error <= " + short_number(*target) +
               " (the threshold); epochs (generations; one NLopt generation is one evaluation) and evaluations to it, "
               "quartiles over successful trials";
      case ProblemMeasure::fitness:
        break;
    }
    return "best fitness <= budget.target; evaluation quartiles over successful trials";
  }
};

struct Summary {
  std::string optimizer;
  int trials = 0;
  int successes = 0;
  double evals_q1 = 0, evals_median = 0, evals_q3 = 0;     // over successful trials
  double epochs_q1 = 0, epochs_median = 0, epochs_q3 = 0;  // over successful trials
  double best_median = 0;
  double reward_q1 = 0, reward_median = 0, reward_q3 = 0, reward_max = 0;  // over all trials
  double evaluations_median = 0;
  double seconds_median = 0;

  nlohmann::json to_json(const Measure& measure) const {
    const bool has_target = measure.has_target();
    nlohmann::json j = {
        {"optimizer", optimizer},
        {"trials", trials},
        {"successes", has_target ? nlohmann::json(successes) : nlohmann::json()},
        {"success_rate", has_target ? nlohmann::json(static_cast<double>(successes) / trials) : nlohmann::json()},
        {"evaluations_to_target",
         {{"q1", double_to_json(evals_q1)},
          {"median", double_to_json(evals_median)},
          {"q3", double_to_json(evals_q3)}}},
        {"best_fitness_median", double_to_json(best_median)},
        {"evaluations_median", double_to_json(evaluations_median)},
        {"seconds_median", seconds_median}};
    if (measure.kind == ProblemMeasure::error)
      j["epochs_to_target"] = {{"q1", double_to_json(epochs_q1)},
                               {"median", double_to_json(epochs_median)},
                               {"q3", double_to_json(epochs_q3)}};
    if (measure.kind == ProblemMeasure::reward) {
      j.erase("evaluations_to_target");
      j["reward"] = {{"q1", double_to_json(reward_q1)},
                     {"median", double_to_json(reward_median)},
                     {"q3", double_to_json(reward_q3)},
                     {"max", double_to_json(reward_max)}};
    }
    return j;
  }
};

Summary summarise(const std::string& optimizer, const std::vector<TrialRecord>& records, const Measure& measure) {
  Summary s;
  s.optimizer = optimizer;
  std::vector<double> evals, epochs, best, rewards, used, seconds;
  for (const auto& r : records) {
    if (r.optimizer != optimizer) continue;
    ++s.trials;
    if (measure.success(r.result)) {
      ++s.successes;
      if (r.result.evaluations_to_target) evals.push_back(static_cast<double>(*r.result.evaluations_to_target));
      if (const auto e = measure.epochs_to_target(r.result)) epochs.push_back(static_cast<double>(*e));
    }
    best.push_back(r.result.best.fitness);
    rewards.push_back(-r.result.best.fitness);
    used.push_back(static_cast<double>(r.result.evaluations));
    seconds.push_back(r.result.seconds);
  }
  s.evals_q1 = quantile(evals, 0.25);
  s.evals_median = median(evals);
  s.evals_q3 = quantile(evals, 0.75);
  s.epochs_q1 = quantile(epochs, 0.25);
  s.epochs_median = median(epochs);
  s.epochs_q3 = quantile(epochs, 0.75);
  s.best_median = median(best);
  s.reward_q1 = quantile(rewards, 0.25);
  s.reward_median = median(rewards);
  s.reward_q3 = quantile(rewards, 0.75);
  s.reward_max = quantile(rewards, 1.0);
  s.evaluations_median = median(used);
  s.seconds_median = median(seconds);
  return s;
}

std::string summary_table(const std::vector<Summary>& rows, const Measure& measure) {
  std::ostringstream out;
  char line[320];
  auto success = [&](const Summary& s) {
    return measure.has_target() ? std::to_string(s.successes) + "/" + std::to_string(s.trials) : std::string("-");
  };
  if (measure.kind == ProblemMeasure::error) {
    std::snprintf(line, sizeof line, "%-22s %8s %9s %8s %8s %9s %9s %9s %10s %9s\n", "optimizer", "success",
                  "epochs q1", "median", "q3", "evals q1", "median", "q3", "med error", "median s");
    out << line;
    for (const auto& s : rows) {
      std::snprintf(line, sizeof line, "%-22s %8s %9s %8s %8s %9s %9s %9s %10s %9.3f\n", s.optimizer.c_str(),
                    success(s).c_str(), short_number(s.epochs_q1).c_str(), short_number(s.epochs_median).c_str(),
                    short_number(s.epochs_q3).c_str(), short_number(s.evals_q1).c_str(),
                    short_number(s.evals_median).c_str(), short_number(s.evals_q3).c_str(),
                    short_number(s.best_median).c_str(), s.seconds_median);
      out << line;
    }
    return out.str();
  }
  if (measure.kind == ProblemMeasure::reward) {
    std::snprintf(line, sizeof line, "%-22s %8s %9s %8s %8s %8s %10s %9s\n", "optimizer", "success", "reward q1",
                  "median", "q3", "max", "med evals", "median s");
    out << line;
    for (const auto& s : rows) {
      std::snprintf(line, sizeof line, "%-22s %8s %9s %8s %8s %8s %10s %9.3f\n", s.optimizer.c_str(),
                    success(s).c_str(), short_number(s.reward_q1).c_str(), short_number(s.reward_median).c_str(),
                    short_number(s.reward_q3).c_str(), short_number(s.reward_max).c_str(),
                    short_number(s.evaluations_median).c_str(), s.seconds_median);
      out << line;
    }
    return out.str();
  }
  std::snprintf(line, sizeof line, "%-22s %9s %10s %10s %10s %12s %9s\n", "optimizer", "success", "evals q1", "median",
                "q3", "median best", "median s");
  out << line;
  for (const auto& s : rows) {
    std::snprintf(line, sizeof line, "%-22s %9s %10s %10s %10s %12s %9.3f\n", s.optimizer.c_str(), success(s).c_str(),
                  short_number(s.evals_q1).c_str(), short_number(s.evals_median).c_str(),
                  short_number(s.evals_q3).c_str(), short_number(s.best_median).c_str(), s.seconds_median);
    out << line;
  }
  return out.str();
}

// Box plots per optimiser of the measure that matters: for a plain task the best fitness of every trial and the
// evaluations to target of the successful ones; for a fitting target the final error and the epochs and
// evaluations to the threshold; for a snake style the final reward.
// Returns whether the PNG was made (gnuplot may be missing).
bool write_distribution_figure(const std::string& out, const std::vector<std::string>& names,
                               const std::vector<TrialRecord>& records, const std::string& task,
                               const Measure& measure) {
  std::ostringstream data;
  data << "# optimizer_index best_fitness evaluations_to_target epochs_to_target reward (NaN: not reached)\n";
  for (const auto& r : records) {
    const auto index = std::find(names.begin(), names.end(), r.optimizer) - names.begin();
    const auto epochs = measure.epochs_to_target(r.result);
    char line[320];
    std::snprintf(line, sizeof line, "%ld %.17g %s %s %.17g\n", static_cast<long>(index),
                  std::max(r.result.best.fitness, 1e-300),
                  r.result.evaluations_to_target ? std::to_string(*r.result.evaluations_to_target).c_str() : "NaN",
                  epochs ? std::to_string(*epochs).c_str() : "NaN", -r.result.best.fitness);
    data << line;
  }
  write_output(out, "compare_trials.dat", data.str());
  std::string xtics;
  for (std::size_t i = 0; i < names.size(); ++i)
    xtics += (i ? ", " : "") + std::string("\"") + names[i] + "\" " + std::to_string(i);
  const std::string common =
      "set termoption noenhanced\nset style fill solid 0.3\nset style data boxplot\nset xtics (" + xtics +
      ") rotate by -30\nset xrange [-0.6:" + std::to_string(names.size() - 0.4) + "]\nunset key\nset grid ytics\n";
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
  auto reached_panel = [&](const std::string& column) {
    // An empty panel with a range that suits a linear and a log axis alike (a log axis refuses 0).
    return reached.empty() ? std::string(
                                 "set label 1 'no trial reached the target' at graph 0.5, graph 0.5 center\n"
                                 "set yrange [1:10]\nunset ytics\nplot NaN notitle\nunset label 1\nset ytics\n"
                                 "set yrange [*:*]\n")
                           : panel(column, reached);
  };
  std::string script;
  if (measure.kind == ProblemMeasure::reward) {
    const std::string target_line =
        measure.target ? "set arrow 1 from graph 0, first " + std::to_string(*measure.target) + " to graph 1, first " +
                             std::to_string(*measure.target) + " nohead dashtype 2 lc rgb 'red'\n"
                       : std::string();
    script = "set title 'compare on " + task + ": final reward per trial (higher is better)'\n" + common + target_line +
             "set ylabel 'reward'\n" + panel("5", all);
    return render_figure(out, "compare", script, 700, 500);
  }
  if (measure.kind == ProblemMeasure::error) {
    script = "set multiplot layout 1,3 title 'compare on " + task +
             " (threshold: error <= " + short_number(*measure.target) + ")'\n" + common +
             "set logscale y\nset format y '%g'\nset title 'final error per trial'\n" + panel("2", all) +
             "set title 'epochs to threshold (successful trials)'\n" + reached_panel("4") +
             "set title 'evaluations to threshold (successful trials)'\n" + reached_panel("3") + "unset multiplot\n";
    return render_figure(out, "compare", script, 1500, 500);
  }
  script = "set multiplot layout 1,2 title 'compare on " + task + "'\n" + common +
           "set logscale y\nset format y '%g'\nset title 'best fitness per trial'\n" + panel("2", all) +
           "unset logscale y\nset format y '%g'\nset title 'evaluations to target (successful trials)'\n" +
           reached_panel("3") + "unset multiplot\n";
  return render_figure(out, "compare", script, 1100, 500);
}

struct CompareCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;

  void run() const {
    Settings given = flags.settings();
    given.reject_unknown({"task", "dim", "task_settings", "optimizers", "optimizer_params", "trials", "seed", "threads",
                          "evaluator", "max_evals", "max_generations", "target", "max_seconds", "out"});
    CheckpointSession session(checkpoint, "compare", given, {"out", "threads", "evaluator"});
    const Settings& settings = session.settings();
    const std::unique_ptr<TaskFamily> family = resolve_task_family(settings);
    const bool compositional = dynamic_cast<const PlainTaskFamily*>(family.get()) == nullptr;
    // Worker ranks rebuild the task from its description, and a compositional problem's frozen basis is not in it.
    if (compositional && settings.text("evaluator", "openmp") == "mpi")
      throw ConfigError(settings.source("evaluator"), "'mpi'",
                        "the compositional task " + family->name() +
                            " is built per trial seed and cannot be rebuilt on worker ranks; use openmp or serial");
    const std::unique_ptr<Evaluator> evaluator = resolve_evaluator(settings);
    const SearchSpace space = family->search_space();
    const std::optional<FamilyBudget> family_budget = family->default_budget();
    const bool budget_given =
        settings.has("max_evals") || settings.has("max_generations") || settings.has("max_seconds");
    Budget budget = resolve_budget(
        settings, family_budget ? family_budget->evaluations : 10000 * static_cast<std::uint64_t>(space.lower.size()));
    const std::string budget_rule = budget_given    ? std::string("as given")
                                    : family_budget ? family_budget->rule
                                                    : "10000 x dimension evaluations (compare's default)";
    Measure measure;
    measure.kind = family->measure();
    if (measure.kind == ProblemMeasure::reward) {
      // A reward target decides success only; every run spends the whole budget, so the rewards compare.
      measure.target = budget.target;
      budget.target.reset();
    } else {
      // Success means reaching the family's threshold (a known optimum to 1e-8, fit's 0.9) unless a target is given.
      if (!budget.target) budget.target = family->threshold();
      measure.target = budget.target;
    }
    budget.validate();
    const auto trials = static_cast<int>(settings.integer("trials", 11, 1, 100000));
    const auto first_seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
    const std::vector<std::string> names = settings.list("optimizers", "cma-es");
    // Build each optimiser once up front so that an unknown name or bad parameter fails before any run.
    nlohmann::json parameters = nlohmann::json::object();
    for (const auto& name : names)
      parameters[name] =
          make_optimizer(name, space, optimizer_parameters(settings, name, true), first_seed)->parameters();
    const std::string out = settings.text("out", "");
    const nlohmann::json measure_json = {
        {"name", measure_name(measure.kind)},
        {"target", measure.target ? double_to_json(*measure.target) : nlohmann::json()},
        {"success", measure.success_rule()}};
    session.begin({{"task", family->describe()},
                   {"optimizers", names},
                   {"optimizer_parameters", parameters},
                   {"trials", trials},
                   {"first_seed", first_seed},
                   {"measure", measure_json},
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
        if (!current.is_null())
          resumed_generation = current.at("state").at("run").at("generations").get<std::uint64_t>();
      });
    if (!out.empty()) prepare_output_folder(out);

    Progress progress(quiet);
    // The problem of each trial seed, built once: every optimiser of a trial faces the same basis. A resumed
    // comparison trains it again, to the same bits.
    std::map<std::uint64_t, SeededProblem> problems;
    auto problem_for = [&](std::uint64_t seed) -> const SeededProblem& {
      const auto it = problems.find(seed);
      if (it != problems.end()) return it->second;
      const std::string what = "basis for seed " + std::to_string(seed) + ": ";
      SeededProblem problem = family->problem(seed, *evaluator, [&](const BasisProgress& p) {
        progress.update(what + p.task + " (" + std::to_string(p.index + 1) + "/" + std::to_string(p.count) +
                        "), epoch " + std::to_string(p.epoch) + ", loss " + short_number(p.loss));
      });
      if (!problem.basis.is_null()) {
        std::string reached;
        for (const auto& t : problem.basis["basis"]["tasks"])
          reached += (reached.empty() ? "" : ", ") + t["name"].get<std::string>() + " " +
                     short_number(double_from_json(t["error"], "error")) + " in " +
                     std::to_string(t["epochs"].get<std::uint64_t>()) + " epochs";
        progress.line(what + reached);
        if (!out.empty()) {
          prepare_output_folder((std::filesystem::path(out) / "basis").string());
          write_output(out, "basis/seed-" + std::to_string(seed) + ".json", problem.basis.dump(1) + "\n");
        }
      }
      return problems.emplace(seed, std::move(problem)).first->second;
    };
    const std::size_t resumed_runs = records.size();
    for (std::size_t n = 0; n < names.size(); ++n) {
      const std::string& name = names[n];
      for (int trial = 0; trial < trials; ++trial) {
        // Runs go in the order optimiser, then trial; those the checkpoint holds are done.
        if (n * static_cast<std::size_t>(trials) + static_cast<std::size_t>(trial) < resumed_runs) continue;
        const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(trial);
        const Task& task = *problem_for(seed).task;
        const std::unique_ptr<Optimizer> optimizer =
            make_optimizer(name, space, optimizer_parameters(settings, name, true), seed);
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
        auto shown = [&](double fitness) {
          return measure.kind == ProblemMeasure::reward
                     ? "reward " + short_number(-fitness)
                     : std::string(measure_name(measure.kind)) + " " + short_number(fitness);
        };
        options.callbacks.push_back([&](const GenerationRecord& r, const Optimizer&) {
          progress.update(label + ": " + std::to_string(r.evaluations) + " evaluations, best " + shown(r.best_fitness));
          return true;
        });
        records.push_back({name, trial, seed, compctl::run(*optimizer, task, *evaluator, options)});
        const RunResult& r = records.back().result;
        if (session.active()) {
          nlohmann::json finished = run_key;
          finished["result"] = r.to_json();
          done.push_back(finished);
          session.write({{"done", done}, {"current", nullptr}});
        }
        progress.update(label + ": best " + shown(r.best.fitness) + " after " + std::to_string(r.evaluations) +
                        " evaluations (" + std::string(stop_name(r.stop_reason)) + ")");
      }
    }
    progress.line("compare: " + std::to_string(records.size()) + " runs done");

    // How well the reference learner did on the bases: a basis task that missed its threshold makes that trial's
    // problem harder for every optimiser alike.
    nlohmann::json bases = nlohmann::json::array();
    std::size_t basis_tasks = 0, basis_reached = 0;
    for (const auto& [seed, problem] : problems) {
      if (problem.basis.is_null()) continue;
      nlohmann::json tasks = nlohmann::json::array();
      for (const auto& t : problem.basis["basis"]["tasks"]) {
        ++basis_tasks;
        basis_reached += t["reached_threshold"].get<bool>();
        tasks.push_back({{"name", t["name"]},
                         {"loss", t["error"]},
                         {"epochs", t["epochs"]},
                         {"evaluations", t["evaluations"]},
                         {"reached_threshold", t["reached_threshold"]}});
      }
      bases.push_back({{"seed", seed}, {"file", "basis/seed-" + std::to_string(seed) + ".json"}, {"tasks", tasks}});
    }
    std::vector<Summary> summaries;
    for (const auto& name : names) summaries.push_back(summarise(name, records, measure));
    const bool has_target = measure.has_target();
    const std::string table = summary_table(summaries, measure);
    const bool error_measure = measure.kind == ProblemMeasure::error;
    const bool reward_measure = measure.kind == ProblemMeasure::reward;

    bool figure = false;
    if (!out.empty()) {
      nlohmann::json runs = nlohmann::json::array(), summary = nlohmann::json::array();
      std::ostringstream trials_csv, summary_csv;
      trials_csv << "optimizer,trial,seed,best_fitness,evaluations,evaluations_to_target,success,stop_reason,seconds"
                 << (error_measure    ? ",epochs_to_target"
                     : reward_measure ? ",reward"
                                      : "")
                 << "\n";
      for (const auto& r : records) {
        const auto& res = r.result;
        const auto epochs = measure.epochs_to_target(res);
        nlohmann::json run = {
            {"optimizer", r.optimizer},
            {"trial", r.trial + 1},
            {"seed", r.seed},
            {"best_fitness", double_to_json(res.best.fitness)},
            {"best_genotype", vector_to_json(res.best.x)},
            {"evaluations", res.evaluations},
            {"generations", res.generations},
            {"evaluations_to_target",
             res.evaluations_to_target ? nlohmann::json(*res.evaluations_to_target) : nlohmann::json()},
            {"success", has_target ? nlohmann::json(measure.success(res)) : nlohmann::json()},
            {"stop_reason", stop_name(res.stop_reason)},
            {"non_finite", res.non_finite},
            {"seconds", res.seconds}};
        if (error_measure) run["epochs_to_target"] = epochs ? nlohmann::json(*epochs) : nlohmann::json();
        if (reward_measure) run["reward"] = double_to_json(-res.best.fitness);
        if (compositional && family->seeded()) run["basis"] = "basis/seed-" + std::to_string(r.seed) + ".json";
        runs.push_back(std::move(run));
        char line[512];
        std::snprintf(line, sizeof line, "%s,%d,%llu,%.17g,%llu,%s,%s,%s,%.6f", r.optimizer.c_str(), r.trial + 1,
                      static_cast<unsigned long long>(r.seed), res.best.fitness,
                      static_cast<unsigned long long>(res.evaluations),
                      res.evaluations_to_target ? std::to_string(*res.evaluations_to_target).c_str() : "",
                      has_target ? (measure.success(res) ? "true" : "false") : "",
                      std::string(stop_name(res.stop_reason)).c_str(), res.seconds);
        trials_csv << line;
        if (error_measure) trials_csv << "," << (epochs ? std::to_string(*epochs) : std::string());
        if (reward_measure) {
          std::snprintf(line, sizeof line, ",%.17g", -res.best.fitness);
          trials_csv << line;
        }
        trials_csv << "\n";
      }
      summary_csv << "optimizer,trials,successes,success_rate,evals_q1,evals_median,evals_q3,best_fitness_median,"
                     "seconds_median"
                  << (error_measure    ? ",epochs_q1,epochs_median,epochs_q3"
                      : reward_measure ? ",reward_q1,reward_median,reward_q3,reward_max"
                                       : "")
                  << "\n";
      for (const auto& s : summaries) {
        summary.push_back(s.to_json(measure));
        char line[512];
        std::snprintf(line, sizeof line, "%s,%d,%d,%.6g,%.10g,%.10g,%.10g,%.10g,%.6f", s.optimizer.c_str(), s.trials,
                      s.successes, static_cast<double>(s.successes) / s.trials, s.evals_q1, s.evals_median, s.evals_q3,
                      s.best_median, s.seconds_median);
        summary_csv << line;
        if (error_measure) {
          std::snprintf(line, sizeof line, ",%.10g,%.10g,%.10g", s.epochs_q1, s.epochs_median, s.epochs_q3);
          summary_csv << line;
        }
        if (reward_measure) {
          std::snprintf(line, sizeof line, ",%.10g,%.10g,%.10g,%.10g", s.reward_q1, s.reward_median, s.reward_q3,
                        s.reward_max);
          summary_csv << line;
        }
        summary_csv << "\n";
      }
      nlohmann::json report_settings = {
          {"task", family->describe()},
          {"optimizers", names},
          {"optimizer_parameters", parameters},
          {"trials", trials},
          {"seeds", {{"first", first_seed}, {"rule", "trial i (1-based) uses seed first + i - 1"}}},
          {"evaluator", evaluator->describe()},
          {"budget", budget.to_json()},
          {"budget_rule", budget_rule + ", the same for every optimiser"},
          {"measure", measure_json},
          {"success", measure.success_rule()}};
      if (compositional && family->seeded()) {
        report_settings["basis"] =
            "per trial seed, trained by basis_learner and written to basis/seed-<seed>.json (a controller file: "
            "fit:<NAME> with {\"pretrained\": that file} is the same problem)";
      }
      nlohmann::json report = {{"command", "compare"},
                               {"build", build_info()},
                               {"settings", report_settings},
                               {"summary", summary},
                               {"runs", runs}};
      if (!bases.empty()) report["bases"] = bases;
      write_output(out, "compare.json", report.dump(1) + "\n");
      write_output(out, "compare.csv", summary_csv.str());
      write_output(out, "trials.csv", trials_csv.str());
      figure = write_distribution_figure(out, names, records, family->name(), measure);
    }
    if (compositional) {
      const nlohmann::json d = family->describe();
      const std::string basis_summary = basis_tasks && measure.kind == ProblemMeasure::error
                                            ? "; " + std::to_string(basis_reached) + "/" + std::to_string(basis_tasks) +
                                                  " basis tasks reached their threshold"
                                            : std::string();
      std::string basis;
      for (const auto& b : d["basis"]) basis += (basis.empty() ? "" : ",") + b.get<std::string>();
      std::printf(
          "compare on %s (dimension %lld), %d trials; measure: %s, success: %s\nbudget %llu evaluations per "
          "run for every optimiser (%s)\nbasis per trial seed: %s, trained by %s%s\n\n%s",
          family->name().c_str(), static_cast<long long>(space.lower.size()), trials, measure_name(measure.kind),
          measure.success_rule().c_str(), static_cast<unsigned long long>(budget.max_evaluations), budget_rule.c_str(),
          basis.empty() ? "none" : basis.c_str(), d["basis_learner"]["optimizer"].get<std::string>().c_str(),
          basis_summary.c_str(), table.c_str());
    } else {
      std::printf("%s on %s (dimension %lld), %d trials, target %s, budget %llu evaluations\n\n%s", "compare",
                  family->name().c_str(), static_cast<long long>(space.lower.size()), trials,
                  has_target ? short_number(*measure.target).c_str() : "none",
                  static_cast<unsigned long long>(budget.max_evaluations), table.c_str());
    }
    if (!out.empty())
      std::printf("\nwritten %s/compare.json, compare.csv, trials.csv%s%s\n", out.c_str(), figure ? ", compare.png" : "",
                  bases.empty() ? "" : ", basis/ (one controller file per seed)");
    if (session.active()) std::printf("checkpoint %s\n", session.describe().c_str());
    if (session.resuming())
      std::printf("resumed after %zu finished runs, at generation %llu of the run under way\n", resumed_runs,
                  static_cast<unsigned long long>(resumed_generation));
  }
};

}  // namespace

void add_compare_command(CLI::App& app) {
  auto state = std::make_shared<CompareCommand>();
  CLI::App* command =
      app.add_subcommand("compare",
                         "run several optimisers on the same task and seeds (fit:<NAME>, snake:<style>: on a basis "
                         "trained per seed); writes DIR/compare.json and CSVs");
  add_problem_flags(*command, state->flags);
  state->flags.add(*command, "optimizers", "comma-separated optimiser names, default cma-es");
  state->flags.add(*command, "optimizer-params",
                   "parameters per optimiser as a JSON object keyed by name, e.g. '{\"cma-es\":{\"popsize\":20}}'");
  state->flags.add(*command, "trials", "trials per optimiser (seeds seed .. seed + trials - 1), default 11");
  add_config_flag(*command, state->flags);
  add_checkpoint_flags(*command, state->checkpoint, 50, "generations of the run under way");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
