#include "compare.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/names.hpp>
#include <compctl/core/statistics.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/core/units.hpp>
#include <compctl/optimizers/registry.hpp>

#include "format.hpp"
#include "gnuplot.hpp"
#include "output.hpp"

namespace compctl {
namespace {

// The budget, its rule and the measure: the limits given or the family's (or compare's default); success means
// reaching the family's threshold (a known optimum to 1e-8, fit's 0.9) unless a target is given. A reward target
// decides success only: every run spends the whole budget, so the rewards compare.
void resolve_budget_and_measure(const CompareSpec& spec, ComparePlan& plan) {
  const TaskFamily& family = *spec.family;
  const std::optional<FamilyBudget> family_budget = family.default_budget();
  const std::uint64_t default_evals =
      family_budget ? family_budget->evaluations : 10000 * static_cast<std::uint64_t>(family.dimension());
  Budget budget = spec.limits.value_or(Budget{});
  if (spec.target) budget.target = spec.target;
  if (!budget.max_evaluations && !budget.max_generations && budget.max_seconds == 0.0)
    budget.max_evaluations = default_evals;
  plan.budget_rule = spec.limits     ? std::string("as given")
                     : family_budget ? family_budget->rule
                                     : "10000 x dimension evaluations (compare's default)";
  plan.measure.kind = family.measure();
  if (plan.measure.kind == ProblemMeasure::reward) {
    plan.measure.target = budget.target;
    budget.target.reset();
  } else {
    if (!budget.target) budget.target = family.threshold();
    plan.measure.target = budget.target;
  }
  budget.validate();
  plan.budget = budget;
}

// Each optimiser once (a repeated name would count its trials twice), and parameters only for those compared (a
// misspelt or unkeyed parameters object would otherwise be ignored).
void check_optimizer_names(const CompareSpec& spec) {
  std::string listed;
  for (const auto& name : spec.optimizers) listed += (listed.empty() ? "" : ",") + name;
  if (spec.optimizers.empty()) throw ConfigError("optimizers", "''", "must name at least one optimiser");
  require_distinct(spec.optimizers, "optimizers");
  if (!spec.optimizer_parameters.is_object())
    throw ConfigError("optimizer_params", spec.optimizer_parameters.dump(),
                      "must be an object keyed by optimiser name");
  for (const auto& [key, value] : spec.optimizer_parameters.items())
    if (std::find(spec.optimizers.begin(), spec.optimizers.end(), key) == spec.optimizers.end())
      throw ConfigError("optimizer_params." + key, value.dump(),
                        "is not an optimiser compared here (" + listed + ")" + did_you_mean(key, spec.optimizers) +
                            "; the parameters are keyed by name, e.g. {\"cma-es\": {\"popsize\": 20}}");
}

nlohmann::json parameters_of(const CompareSpec& spec, const std::string& name) {
  const auto it = spec.optimizer_parameters.find(name);
  return it == spec.optimizer_parameters.end() ? nlohmann::json::object() : *it;
}

CompareSummary summarise(const std::string& optimizer, const std::vector<CompareRun>& runs,
                         const CompareMeasure& measure) {
  CompareSummary s;
  s.optimizer = optimizer;
  std::vector<double> evals, epochs, best, rewards, used, seconds;
  for (const auto& r : runs) {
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

// How well the reference learner did on the bases: a basis task that missed its threshold makes that trial's
// problem harder for every optimiser alike.
void summarise_bases(const std::map<std::uint64_t, SeededProblem>& problems, CompareResult& result) {
  for (const auto& [seed, problem] : problems) {
    if (problem.basis.is_null()) continue;
    nlohmann::json tasks = nlohmann::json::array();
    for (const auto& t : problem.basis["basis"]["tasks"]) {
      ++result.basis_tasks;
      result.basis_reached += t["reached_threshold"].get<bool>();
      tasks.push_back({{"name", t["name"]},
                       {"loss", t["error"]},
                       {"epochs", t["epochs"]},
                       {"evaluations", t["evaluations"]},
                       {"reached_threshold", t["reached_threshold"]}});
    }
    result.bases.push_back(
        {{"seed", seed}, {"file", "basis/seed-" + std::to_string(seed) + ".json"}, {"tasks", tasks}});
  }
}

// A seed's trained basis, told to the callbacks: a line with each basis task's loss, then the basis itself.
void tell_basis(std::uint64_t seed, const nlohmann::json& basis, const CompareCallbacks& callbacks) {
  if (basis.is_null()) return;
  std::string reached;
  for (const auto& t : basis["basis"]["tasks"])
    reached += (reached.empty() ? "" : ", ") + t["name"].get<std::string>() + " " +
               short_number(double_from_json(t["error"], "error")) + " in " +
               std::to_string(t["epochs"].get<std::uint64_t>()) + " epochs";
  if (callbacks.line) callbacks.line("basis for seed " + std::to_string(seed) + ": " + reached);
  if (callbacks.basis) callbacks.basis(seed, basis);
}

// The problem of each trial seed, built once: every optimiser of a trial faces the same basis. A resumed
// comparison trains it again, to the same bits.
class Problems {
 public:
  Problems(const TaskFamily& family, Evaluator& evaluator, const CompareCallbacks& callbacks)
      : family_(family), evaluator_(evaluator), callbacks_(callbacks) {}

  const SeededProblem& of(std::uint64_t seed) {
    const auto it = problems_.find(seed);
    if (it != problems_.end()) return it->second;
    const std::string what = "basis for seed " + std::to_string(seed) + ": ";
    SeededProblem problem = family_.problem(seed, evaluator_, [&](const BasisProgress& p) {
      if (callbacks_.progress)
        callbacks_.progress(what + p.task + " (" + std::to_string(p.index + 1) + "/" + std::to_string(p.count) +
                            "), epoch " + std::to_string(p.epoch) + ", loss " + short_number(p.loss));
    });
    tell_basis(seed, problem.basis, callbacks_);
    return problems_.emplace(seed, std::move(problem)).first->second;
  }
  const std::map<std::uint64_t, SeededProblem>& all() const { return problems_; }

 private:
  const TaskFamily& family_;
  Evaluator& evaluator_;
  const CompareCallbacks& callbacks_;
  std::map<std::uint64_t, SeededProblem> problems_;
};

std::string shown(const CompareMeasure& measure, double fitness) {
  return measure.kind == ProblemMeasure::reward ? "reward " + short_number(-fitness)
                                                : std::string(measure_name(measure.kind)) + " " + short_number(fitness);
}

CompareRun run_one(const CompareSpec& spec, const ComparePlan& plan, CompareRun key, const Task& task,
                   Evaluator& evaluator, const CompareCallbacks& callbacks, bool first_unfinished) {
  const std::unique_ptr<Optimizer> optimizer =
      make_optimizer(key.optimizer, plan.family->search_space(), parameters_of(spec, key.optimizer), key.seed);
  RunOptions options;
  options.budget = plan.budget;
  options.record_history = false;
  if (first_unfinished && callbacks.resume) options.resume = callbacks.resume(key.optimizer, key.trial, *optimizer);
  if (callbacks.generation)
    options.state_callbacks.push_back(
        [&](const RunResult& so_far, const Optimizer& o) { callbacks.generation(key, so_far, o); });
  const std::string label =
      key.optimizer + " trial " + std::to_string(key.trial + 1) + "/" + std::to_string(plan.trials);
  if (callbacks.progress)
    options.callbacks.push_back([&](const GenerationRecord& r, const Optimizer&) {
      callbacks.progress(label + ": " + std::to_string(r.evaluations) + " evaluations, best " +
                         shown(plan.measure, r.best_fitness));
      return true;
    });
  key.result = compctl::run(*optimizer, task, evaluator, options);
  if (callbacks.progress)
    callbacks.progress(label + ": best " + shown(plan.measure, key.result.best.fitness) + " after " +
                       std::to_string(key.result.evaluations) + " evaluations (" +
                       std::string(stop_name(key.result.stop_reason)) + ")");
  return key;
}

// A run's place in the results: optimiser (in the plan's order), then trial.
std::size_t run_index(const ComparePlan& plan, const CompareRun& run) {
  const auto n = static_cast<std::size_t>(std::find(plan.optimizers.begin(), plan.optimizers.end(), run.optimizer) -
                                          plan.optimizers.begin());
  return n * static_cast<std::size_t>(plan.trials) + static_cast<std::size_t>(run.trial);
}

Budget budget_from_json(const nlohmann::json& j) {
  Budget b;
  b.max_evaluations = j.at("max_evaluations").get<std::uint64_t>();
  b.max_generations = j.at("max_generations").get<std::uint64_t>();
  if (!j.at("target").is_null()) b.target = double_from_json(j.at("target"), "target");
  b.max_seconds = j.at("max_seconds").get<double>();
  return b;
}

// The runs of one trial seed not finished yet, as a unit of work (core/units.hpp): what run_compare_unit needs
// to rebuild the family and the plan on another rank (the budget as resolved, so that it resolves the same).
nlohmann::json trial_unit(const CompareSpec& spec, const ComparePlan& plan, int trial,
                          const std::vector<std::string>& optimizers) {
  nlohmann::json parameters = nlohmann::json::object();
  for (const auto& o : optimizers) parameters[o] = parameters_of(spec, o);
  return {{"kind", "compare-trial"},
          {"family", plan.family->recipe()},
          {"optimizers", optimizers},
          {"optimizer_parameters", parameters},
          {"budget", plan.budget.to_json()},
          {"first_seed", plan.first_seed},
          {"trial", trial}};
}

// The runs not in spec.finished, one unit per trial seed (its basis trained once, where the unit runs), in
// result.runs as each unit ends; bases gets each seed's basis.
void run_trials_as_units(const CompareSpec& spec, const ComparePlan& plan, UnitExecutor& executor,
                         const CompareCallbacks& callbacks, CompareResult& result,
                         std::map<std::uint64_t, SeededProblem>& bases) {
  if (plan.family->recipe().is_null())
    throw ConfigError("family", "'" + plan.family->name() + "'",
                      "was not made by make_task_family(), so other ranks cannot rebuild it; run it on threads");
  std::vector<nlohmann::json> units;
  for (int trial = 0; trial < plan.trials; ++trial) {
    std::vector<std::string> open;
    for (const auto& o : plan.optimizers)
      if (std::none_of(spec.finished.begin(), spec.finished.end(),
                       [&](const CompareRun& r) { return r.optimizer == o && r.trial == trial; }))
        open.push_back(o);
    // A seed whose runs all finished still trains its basis again, for the results' list of bases.
    if (!open.empty() || plan.family->seeded()) units.push_back(trial_unit(spec, plan, trial, open));
  }
  std::string failure;
  std::size_t ended = 0;
  executor.run(units, [&](std::size_t k, UnitOutcome& outcome) {
    const int trial = units[k]["trial"].get<int>();
    if (!outcome.error.empty() && failure.empty())
      failure = "trial " + std::to_string(trial + 1) + " (seed " + std::to_string(plan.first_seed + trial) +
                "): " + outcome.error;
    if (!outcome.error.empty() || outcome.interrupted) return;
    const auto seed = outcome.result.at("seed").get<std::uint64_t>();
    const nlohmann::json& basis = outcome.result.at("basis");
    if (!basis.is_null()) bases[seed] = {nullptr, basis};
    tell_basis(seed, basis, callbacks);
    for (const auto& j : outcome.result.at("runs")) {
      result.runs.push_back({j.at("optimizer").get<std::string>(), trial, seed, RunResult::from_json(j.at("result"))});
      if (callbacks.finished) callbacks.finished(result.runs.back());
    }
    if (callbacks.progress)
      callbacks.progress("compare: " + std::to_string(++ended) + "/" + std::to_string(units.size()) + " trials done");
  });
  if (stop_requested()) throw Interrupted("stopped on request");
  if (!failure.empty()) throw EvaluationError(0, failure);
}

}  // namespace

nlohmann::json run_compare_unit(const nlohmann::json& unit) {
  CompareSpec spec;
  spec.family = task_family_from_recipe(unit.at("family"));
  spec.optimizers = unit.at("optimizers").get<std::vector<std::string>>();
  spec.optimizer_parameters = unit.at("optimizer_parameters");
  spec.limits = budget_from_json(unit.at("budget"));
  const int trial = unit.at("trial").get<int>();
  spec.trials = trial + 1;
  spec.first_seed = unit.at("first_seed").get<std::uint64_t>();
  const std::uint64_t seed = spec.first_seed + static_cast<std::uint64_t>(trial);
  SerialEvaluator serial;  // one unit per rank at a time: the rank's core is this unit's
  const SeededProblem problem = spec.family->problem(seed, serial);
  nlohmann::json runs = nlohmann::json::array();
  if (spec.optimizers.empty()) return {{"seed", seed}, {"runs", runs}, {"basis", problem.basis}};  // the basis only
  const ComparePlan plan = plan_compare(spec);
  for (const auto& o : plan.optimizers) {
    const CompareRun run = run_one(spec, plan, {o, trial, seed, {}}, *problem.task, serial, {}, false);
    runs.push_back({{"optimizer", o}, {"result", run.result.to_json()}});
  }
  return {{"seed", seed}, {"runs", runs}, {"basis", problem.basis}};
}

bool CompareMeasure::success(const RunResult& r) const {
  if (kind == ProblemMeasure::reward) return target && -r.best.fitness >= *target;
  return r.evaluations_to_target.has_value();
}

std::optional<std::uint64_t> CompareMeasure::epochs_to_target(const RunResult& r) const {
  if (kind == ProblemMeasure::reward || !r.evaluations_to_target) return std::nullopt;
  return r.generations;
}

std::string CompareMeasure::success_rule() const {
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

nlohmann::json CompareMeasure::to_json() const {
  return {{"name", measure_name(kind)},
          {"target", target ? double_to_json(*target) : nlohmann::json()},
          {"success", success_rule()}};
}

nlohmann::json ComparePlan::identity() const {
  return {{"task", family->describe()}, {"optimizers", optimizers}, {"optimizer_parameters", parameters},
          {"trials", trials},           {"first_seed", first_seed}, {"measure", measure.to_json()},
          {"budget", budget.to_json()}};
}

nlohmann::json CompareSummary::to_json(const CompareMeasure& measure) const {
  const bool has_target = measure.target.has_value();
  nlohmann::json j = {
      {"optimizer", optimizer},
      {"trials", trials},
      {"successes", has_target ? nlohmann::json(successes) : nlohmann::json()},
      {"success_rate", has_target ? nlohmann::json(static_cast<double>(successes) / trials) : nlohmann::json()},
      {"evaluations_to_target",
       {{"q1", double_to_json(evals_q1)}, {"median", double_to_json(evals_median)}, {"q3", double_to_json(evals_q3)}}},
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

void check_compare_finished(const ComparePlan& plan, const std::vector<CompareRun>& finished) {
  std::vector<char> seen(plan.optimizers.size() * static_cast<std::size_t>(plan.trials), 0);
  for (std::size_t i = 0; i < finished.size(); ++i) {
    const CompareRun& r = finished[i];
    const std::string what =
        "finished run " + std::to_string(i) + " (" + r.optimizer + " trial " + std::to_string(r.trial) + ")";
    if (std::find(plan.optimizers.begin(), plan.optimizers.end(), r.optimizer) == plan.optimizers.end() ||
        r.trial < 0 || r.trial >= plan.trials)
      throw StateError(what + " is not a run of this comparison");
    if (r.seed != plan.first_seed + static_cast<std::uint64_t>(r.trial))
      throw StateError(what + " has seed " + std::to_string(r.seed) + ", expected " +
                       std::to_string(plan.first_seed + static_cast<std::uint64_t>(r.trial)));
    if (seen[run_index(plan, r)]++) throw StateError(what + " is there twice");
  }
}

ComparePlan plan_compare(const CompareSpec& spec) {
  if (!spec.family) throw ConfigError("family", "none", "must be set");
  if (spec.trials < 1) throw ConfigError("trials", std::to_string(spec.trials), "must be >= 1");
  check_optimizer_names(spec);
  ComparePlan plan;
  plan.family = spec.family;
  plan.optimizers = spec.optimizers;
  plan.trials = spec.trials;
  plan.first_seed = spec.first_seed;
  plan.compositional = dynamic_cast<const PlainTaskFamily*>(spec.family.get()) == nullptr;
  resolve_budget_and_measure(spec, plan);
  // Build each optimiser once up front so that an unknown name or bad parameter fails before any run.
  const SearchSpace space = spec.family->search_space();
  plan.parameters = nlohmann::json::object();
  for (const auto& name : plan.optimizers)
    plan.parameters[name] = make_optimizer(name, space, parameters_of(spec, name), spec.first_seed)->parameters();
  check_compare_finished(plan, spec.finished);
  return plan;
}

CompareResult compare(const CompareSpec& spec, Evaluator& evaluator, const CompareCallbacks& callbacks,
                      UnitExecutor* units) {
  CompareResult result;
  result.plan = plan_compare(spec);
  const ComparePlan& plan = result.plan;
  result.evaluator = units ? describe_units(*units, 1) : evaluator.describe();  // run_compare_unit: serial
  result.runs = spec.finished;
  std::vector<char> done(plan.optimizers.size() * static_cast<std::size_t>(plan.trials), 0);
  for (const auto& r : spec.finished) done[run_index(plan, r)] = 1;
  std::map<std::uint64_t, SeededProblem> bases;
  if (units) {
    run_trials_as_units(spec, plan, *units, callbacks, result, bases);
  } else {
    Problems problems(*plan.family, evaluator, callbacks);
    bool first_unfinished = true;  // the run a checkpoint may hold the state of
    for (std::size_t n = 0; n < plan.optimizers.size(); ++n)
      for (int trial = 0; trial < plan.trials; ++trial) {
        const CompareRun key{plan.optimizers[n], trial, plan.first_seed + static_cast<std::uint64_t>(trial), {}};
        if (done[run_index(plan, key)]) continue;
        const Task& task = *problems.of(key.seed).task;
        result.runs.push_back(run_one(spec, plan, key, task, evaluator, callbacks, first_unfinished));
        first_unfinished = false;
        if (callbacks.finished) callbacks.finished(result.runs.back());
      }
    // Seeds whose runs all finished before a resume: their bases again, for the results' list of bases.
    if (plan.family->seeded())
      for (int trial = 0; trial < plan.trials; ++trial)
        problems.of(plan.first_seed + static_cast<std::uint64_t>(trial));
    bases = problems.all();
  }
  // Optimiser, then trial, however the runs were resumed or where they ran.
  std::sort(result.runs.begin(), result.runs.end(),
            [&](const CompareRun& a, const CompareRun& b) { return run_index(plan, a) < run_index(plan, b); });
  if (callbacks.line) callbacks.line("compare: " + std::to_string(result.runs.size()) + " runs done");
  summarise_bases(bases, result);
  for (const auto& name : plan.optimizers) result.summaries.push_back(summarise(name, result.runs, plan.measure));
  return result;
}

nlohmann::json CompareResult::to_json() const {
  const CompareMeasure& measure = plan.measure;
  const bool seeded_basis = plan.compositional && plan.family->seeded();
  nlohmann::json runs_json = nlohmann::json::array(), summary = nlohmann::json::array();
  for (const auto& r : runs) {
    const auto& res = r.result;
    const auto epochs = measure.epochs_to_target(res);
    nlohmann::json run = {{"optimizer", r.optimizer},
                          {"trial", r.trial + 1},
                          {"seed", r.seed},
                          {"best_fitness", double_to_json(res.best.fitness)},
                          {"best_genotype", vector_to_json(res.best.x)},
                          {"evaluations", res.evaluations},
                          {"generations", res.generations},
                          {"evaluations_to_target",
                           res.evaluations_to_target ? nlohmann::json(*res.evaluations_to_target) : nlohmann::json()},
                          {"success", measure.target ? nlohmann::json(measure.success(res)) : nlohmann::json()},
                          {"stop_reason", stop_name(res.stop_reason)},
                          {"non_finite", res.non_finite},
                          {"seconds", res.seconds}};
    if (measure.kind == ProblemMeasure::error)
      run["epochs_to_target"] = epochs ? nlohmann::json(*epochs) : nlohmann::json();
    if (measure.kind == ProblemMeasure::reward) run["reward"] = double_to_json(-res.best.fitness);
    if (seeded_basis) run["basis"] = "basis/seed-" + std::to_string(r.seed) + ".json";
    runs_json.push_back(std::move(run));
  }
  for (const auto& s : summaries) summary.push_back(s.to_json(measure));
  nlohmann::json settings = {
      {"task", plan.family->describe()},
      {"optimizers", plan.optimizers},
      {"optimizer_parameters", plan.parameters},
      {"trials", plan.trials},
      {"seeds", {{"first", plan.first_seed}, {"rule", "trial i (1-based) uses seed first + i - 1"}}},
      {"evaluator", evaluator},
      {"budget", plan.budget.to_json()},
      {"budget_rule", plan.budget_rule + ", the same for every optimiser"},
      {"measure", measure.to_json()},
      {"success", measure.success_rule()}};
  if (seeded_basis)
    settings["basis"] =
        "per trial seed, trained by basis_learner and written to basis/seed-<seed>.json (a controller file: "
        "fit:<NAME> with {\"pretrained\": that file} is the same problem)";
  nlohmann::json report = {{"command", "compare"}, {"settings", settings}, {"summary", summary}, {"runs", runs_json}};
  if (!bases.empty()) report["bases"] = bases;
  return report;
}

std::string CompareResult::trials_csv() const {
  const CompareMeasure& measure = plan.measure;
  const bool error_measure = measure.kind == ProblemMeasure::error;
  const bool reward_measure = measure.kind == ProblemMeasure::reward;
  std::ostringstream csv;
  csv << "optimizer,trial,seed,best_fitness,evaluations,evaluations_to_target,success,stop_reason,seconds"
      << (error_measure    ? ",epochs_to_target"
          : reward_measure ? ",reward"
                           : "")
      << "\n";
  for (const auto& r : runs) {
    const auto& res = r.result;
    const auto epochs = measure.epochs_to_target(res);
    char line[512];
    std::snprintf(line, sizeof line, "%s,%d,%llu,%.17g,%llu,%s,%s,%s,%.6f", r.optimizer.c_str(), r.trial + 1,
                  static_cast<unsigned long long>(r.seed), res.best.fitness,
                  static_cast<unsigned long long>(res.evaluations),
                  res.evaluations_to_target ? std::to_string(*res.evaluations_to_target).c_str() : "",
                  measure.target ? (measure.success(res) ? "true" : "false") : "",
                  std::string(stop_name(res.stop_reason)).c_str(), res.seconds);
    csv << line;
    if (error_measure) csv << "," << (epochs ? std::to_string(*epochs) : std::string());
    if (reward_measure) {
      std::snprintf(line, sizeof line, ",%.17g", -res.best.fitness);
      csv << line;
    }
    csv << "\n";
  }
  return csv.str();
}

std::string CompareResult::summary_csv() const {
  const bool error_measure = plan.measure.kind == ProblemMeasure::error;
  const bool reward_measure = plan.measure.kind == ProblemMeasure::reward;
  std::ostringstream csv;
  csv << "optimizer,trials,successes,success_rate,evals_q1,evals_median,evals_q3,best_fitness_median,seconds_median"
      << (error_measure    ? ",epochs_q1,epochs_median,epochs_q3"
          : reward_measure ? ",reward_q1,reward_median,reward_q3,reward_max"
                           : "")
      << "\n";
  for (const auto& s : summaries) {
    char line[512];
    std::snprintf(line, sizeof line, "%s,%d,%d,%.6g,%.10g,%.10g,%.10g,%.10g,%.6f", s.optimizer.c_str(), s.trials,
                  s.successes, static_cast<double>(s.successes) / s.trials, s.evals_q1, s.evals_median, s.evals_q3,
                  s.best_median, s.seconds_median);
    csv << line;
    if (error_measure) {
      std::snprintf(line, sizeof line, ",%.10g,%.10g,%.10g", s.epochs_q1, s.epochs_median, s.epochs_q3);
      csv << line;
    }
    if (reward_measure) {
      std::snprintf(line, sizeof line, ",%.10g,%.10g,%.10g,%.10g", s.reward_q1, s.reward_median, s.reward_q3,
                    s.reward_max);
      csv << line;
    }
    csv << "\n";
  }
  return csv.str();
}

std::string CompareResult::table() const {
  const CompareMeasure& measure = plan.measure;
  std::ostringstream out;
  char line[320];
  auto success = [&](const CompareSummary& s) {
    return measure.target ? std::to_string(s.successes) + "/" + std::to_string(s.trials) : std::string("-");
  };
  if (measure.kind == ProblemMeasure::error) {
    std::snprintf(line, sizeof line, "%-22s %8s %9s %8s %8s %9s %9s %9s %10s %9s\n", "optimizer", "success",
                  "epochs q1", "median", "q3", "evals q1", "median", "q3", "med error", "median s");
    out << line;
    for (const auto& s : summaries) {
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
    for (const auto& s : summaries) {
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
  for (const auto& s : summaries) {
    std::snprintf(line, sizeof line, "%-22s %9s %10s %10s %10s %12s %9.3f\n", s.optimizer.c_str(), success(s).c_str(),
                  short_number(s.evals_q1).c_str(), short_number(s.evals_median).c_str(),
                  short_number(s.evals_q3).c_str(), short_number(s.best_median).c_str(), s.seconds_median);
    out << line;
  }
  return out.str();
}

std::string CompareResult::headline() const {
  const TaskFamily& family = *plan.family;
  const CompareMeasure& measure = plan.measure;
  char head[2048];
  if (plan.compositional) {
    const nlohmann::json d = family.describe();
    const std::string basis_summary = basis_tasks && measure.kind == ProblemMeasure::error
                                          ? "; " + std::to_string(basis_reached) + "/" + std::to_string(basis_tasks) +
                                                " basis tasks reached their threshold"
                                          : std::string();
    std::string basis;
    for (const auto& b : d["basis"]) {
      if (!basis.empty()) basis += ',';
      basis += b.get<std::string>();
    }
    std::snprintf(head, sizeof head,
                  "compare on %s (dimension %lld), %d trials; measure: %s, success: %s\nbudget %llu evaluations per "
                  "run for every optimiser (%s)\nbasis per trial seed: %s, trained by %s%s\n",
                  family.name().c_str(), static_cast<long long>(family.dimension()), plan.trials,
                  measure_name(measure.kind), measure.success_rule().c_str(),
                  static_cast<unsigned long long>(plan.budget.max_evaluations), plan.budget_rule.c_str(),
                  basis.empty() ? "none" : basis.c_str(), d["basis_learner"]["optimizer"].get<std::string>().c_str(),
                  basis_summary.c_str());
  } else {
    std::snprintf(head, sizeof head, "compare on %s (dimension %lld), %d trials, target %s, budget %llu evaluations\n",
                  family.name().c_str(), static_cast<long long>(family.dimension()), plan.trials,
                  measure.target ? short_number(*measure.target).c_str() : "none",
                  static_cast<unsigned long long>(plan.budget.max_evaluations));
  }
  return head;
}

// For a plain task the best fitness of every trial and the evaluations to target of the successful ones; for a
// fitting target the final error and the epochs and evaluations to the threshold; for a snake style the final
// reward.
CompareFigure CompareResult::figure() const {
  const CompareMeasure& measure = plan.measure;
  const std::vector<std::string>& names = plan.optimizers;
  const std::string task = plan.family->name();
  CompareFigure figure;
  std::ostringstream data;
  data << "# optimizer_index best_fitness evaluations_to_target epochs_to_target reward (NaN: not reached)\n";
  for (const auto& r : runs) {
    const auto index = std::find(names.begin(), names.end(), r.optimizer) - names.begin();
    const auto epochs = measure.epochs_to_target(r.result);
    char line[320];
    std::snprintf(line, sizeof line, "%ld %.17g %s %s %.17g\n", static_cast<long>(index),
                  std::max(r.result.best.fitness, 1e-300),
                  r.result.evaluations_to_target ? std::to_string(*r.result.evaluations_to_target).c_str() : "NaN",
                  epochs ? std::to_string(*epochs).c_str() : "NaN", -r.result.best.fitness);
    data << line;
  }
  figure.data = data.str();
  std::string xtics;
  for (std::size_t i = 0; i < names.size(); ++i)
    xtics += (i ? ", " : "") + std::string("\"") + names[i] + "\" " + std::to_string(i);
  const std::string common =
      "set termoption noenhanced\nset style fill solid 0.3\nset style data boxplot\nset xtics (" + xtics +
      ") rotate by -30\nset xrange [-0.6:" + std::to_string(names.size() - 0.4) + "]\nunset key\nset grid ytics\n";
  // gnuplot's boxplot fails on a box without data, so each panel draws only the optimisers that have some:
  // every optimiser has a best fitness, only those that reached the target have evaluations to it.
  std::string reached, all;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const bool any = std::any_of(runs.begin(), runs.end(), [&](const CompareRun& r) {
      return r.optimizer == names[i] && r.result.evaluations_to_target.has_value();
    });
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on const char* + std::string here.
    if (any) {
      if (!reached.empty()) reached += ' ';
      reached += std::to_string(i);
    }
    if (i) all += ' ';
    all += std::to_string(i);
  }
  auto panel = [&](const std::string& column, const std::string& indices) {
    return "plot for [i in \"" + indices + "\"] 'compare_trials.dat' using (int(i)):($1==int(i) ? $" + column +
           " : NaN):(0.5) lc int(i)+1, '' using 1:" + column + " with points pt 7 ps 0.5 lc rgb 'black'\n";
  };
  auto reached_panel = [&](const std::string& column) {
    // An empty panel with a range that suits a linear and a log axis alike (a log axis refuses 0).
    return reached.empty() ? std::string(
                                 "set label 1 'no trial reached the target' at graph 0.5, graph 0.5 center\n"
                                 "set yrange [1:10]\nunset ytics\nplot NaN notitle\nunset label 1\nset ytics\n"
                                 "set yrange [*:*]\n")
                           : panel(column, reached);
  };
  if (measure.kind == ProblemMeasure::reward) {
    const std::string target_line =
        measure.target ? "set arrow 1 from graph 0, first " + std::to_string(*measure.target) + " to graph 1, first " +
                             std::to_string(*measure.target) + " nohead dashtype 2 lc rgb 'red'\n"
                       : std::string();
    figure.script = "set title 'compare on " + task + ": final reward per trial (higher is better)'\n" + common +
                    target_line + "set ylabel 'reward'\n" + panel("5", all);
    figure.width = 700;
    figure.height = 500;
  } else if (measure.kind == ProblemMeasure::error) {
    figure.script = "set multiplot layout 1,3 title 'compare on " + task +
                    " (threshold: error <= " + short_number(*measure.target) + ")'\n" + common +
                    "set logscale y\nset format y '%g'\nset title 'final error per trial'\n" + panel("2", all) +
                    "set title 'epochs to threshold (successful trials)'\n" + reached_panel("4") +
                    "set title 'evaluations to threshold (successful trials)'\n" + reached_panel("3") +
                    "unset multiplot\n";
    figure.width = 1500;
    figure.height = 500;
  } else {
    figure.script = "set multiplot layout 1,2 title 'compare on " + task + "'\n" + common +
                    "set logscale y\nset format y '%g'\nset title 'best fitness per trial'\n" + panel("2", all) +
                    "unset logscale y\nset format y '%g'\nset title 'evaluations to target (successful trials)'\n" +
                    reached_panel("3") + "unset multiplot\n";
    figure.width = 1100;
    figure.height = 500;
  }
  return figure;
}

bool write_compare_files(const std::string& dir, const CompareResult& result) {
  nlohmann::json report = result.to_json();
  report["build"] = build_info();
  write_output(dir, "compare.json", report.dump(1) + "\n");
  write_output(dir, "compare.csv", result.summary_csv());
  write_output(dir, "trials.csv", result.trials_csv());
  const CompareFigure figure = result.figure();
  write_output(dir, "compare_trials.dat", figure.data);
  return render_figure(dir, "compare", figure.script, figure.width, figure.height);
}

void write_compare_basis(const std::string& dir, std::uint64_t seed, const nlohmann::json& basis) {
  prepare_output_folder((std::filesystem::path(dir) / "basis").string());
  write_output(dir, "basis/seed-" + std::to_string(seed) + ".json", basis.dump(1) + "\n");
}

}  // namespace compctl
