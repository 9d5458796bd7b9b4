#include "function_fitting.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/statistics.hpp>
#include <exception>
#include <map>
#include <numbers>

namespace compctl {
namespace {

constexpr double kPi = std::numbers::pi;

double b1(double x) { return std::sin(x); }
double b2(double x) { return std::sin(2.0 * x); }
double b3(double x) { return std::sin(3.0 * x); }
double t1(double x) { return std::cos(x) / 2.0 + std::sin(2.0 * x) / 2.0; }
double t2(double x) {
  const double s = std::sin(x);
  return s * s * s;
}
double t3(double x) { return 1.0 / (1.0 + std::exp(-20.0 * std::sin(x + kPi / 6.0))) - 0.5; }
double t4(double x) { return (8.0 / (kPi * kPi)) * (std::sin(x) - std::sin(3.0 * x) / 9.0 + std::sin(5.0 * x) / 25.0); }
double t2_cubed_argument(double x) { return std::sin(x * x * x); }

std::vector<std::string> read_names(const nlohmann::json& j, const char* field) {
  const std::string where = std::string("fitting.") + field;
  if (!j.is_array()) throw ConfigError(where, j.dump(), "must be an array of target names");
  std::vector<std::string> names;
  for (const auto& e : j) {
    if (!e.is_string()) throw ConfigError(where, e.dump(), "must be a target name");
    names.push_back(e.get<std::string>());
  }
  return names;
}

}  // namespace

const std::vector<FittingTarget>& fitting_targets() {
  static const std::vector<FittingTarget> all = {
      {"B1", "sin x", b1},
      {"B2", "sin 2x", b2},
      {"B3", "sin 3x", b3},
      {"T1", "cos(x)/2 + sin(2x)/2", t1},
      {"T2", "(sin x)^3", t2},
      {"T3", "sigmoid(20 sin(x + pi/6)) - 0.5", t3},
      {"T4", "(8/pi^2) (sin x - sin(3x)/9 + sin(5x)/25)", t4},
      {"T2-cubed-argument", "sin(x^3)", t2_cubed_argument},
  };
  return all;
}

const FittingTarget& fitting_target(const std::string& name) {
  for (const auto& t : fitting_targets())
    if (t.name == name) return t;
  throw ConfigError("target", "'" + name + "'", "unknown; choose B1, B2, B3, T1, T2, T3, T4 or T2-cubed-argument");
}

std::vector<std::string> basis_names() { return {"B1", "B2", "B3"}; }
std::vector<std::string> target_names() { return {"T1", "T2", "T3", "T4"}; }

// ---------------------------------------------------------------------------------------------------------
// FittingSamples

// The samples' one field list (core/fields.hpp).
template <typename V>
void visit(FittingSamples& s, V&& v) {
  v("steps", s.steps, between(1, 1000000));
  v("period", s.period, between(1, 1000000));
}

void FittingSamples::validate() const { check_fields(*this, "samples"); }

nlohmann::json FittingSamples::to_json() const {
  nlohmann::json j = fields_to_json(*this);
  j["phase"] = "x_t = t * 2 pi / period, t = 0 .. steps - 1";
  j["input"] = "cos(x_t)";
  j["loss"] = "sum over t of (out_t - f(x_t))^2";
  j["initial_state"] = 0;
  return j;
}

FittingSamples FittingSamples::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("samples", j.dump(), "must be a JSON object");
  FittingSamples s;
  // The descriptive fields of to_json() are accepted back but carry no setting.
  read_fields(j, "samples", s, {"phase", "input", "loss", "initial_state"});
  s.validate();
  return s;
}

// ---------------------------------------------------------------------------------------------------------
// FunctionFitting

FunctionFitting::FunctionFitting(std::vector<std::string> targets, FittingSamples samples)
    : targets_(std::move(targets)), samples_(samples) {
  samples_.validate();
  if (targets_.empty()) throw ConfigError("targets", "[]", "at least one target is needed");
  const int n = samples_.steps;
  phases_.resize(n);
  inputs_.resize(1, n);
  for (int t = 0; t < n; ++t) {
    phases_[t] = static_cast<double>(t) * (2.0 * kPi) / static_cast<double>(samples_.period);
    inputs_(0, t) = std::cos(phases_[t]);
  }
  for (const auto& name : targets_) {
    const FittingTarget& target = fitting_target(name);
    Eigen::VectorXd values(n);
    for (int t = 0; t < n; ++t) values[t] = target.f(phases_[t]);
    values_.push_back(std::move(values));
  }
}

std::string FunctionFitting::task_name(std::size_t task) const {
  if (task >= targets_.size())
    throw ConfigError("task", std::to_string(task),
                      "the objective has " + std::to_string(targets_.size()) + " targets");
  return targets_[task];
}

nlohmann::json FunctionFitting::describe() const {
  nlohmann::json formulas = nlohmann::json::array();
  for (const auto& name : targets_) formulas.push_back(fitting_target(name).formula);
  return {{"name", "function-fitting"}, {"targets", targets_}, {"formulas", formulas}, {"samples", samples_.to_json()}};
}

const Eigen::VectorXd& FunctionFitting::target(std::size_t task) const {
  if (task >= targets_.size())
    throw ConfigError("task", std::to_string(task),
                      "the objective has " + std::to_string(targets_.size()) + " targets");
  return values_[task];
}

double FunctionFitting::output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const {
  const Eigen::VectorXd& y = target(task);
  if (outputs.rows() < 1 || outputs.cols() != y.size())
    throw ConfigError("outputs", std::to_string(outputs.rows()) + "x" + std::to_string(outputs.cols()),
                      "expected at least one output row of " + std::to_string(y.size()) + " steps");
  double error = 0.0;
  for (Eigen::Index t = 0; t < y.size(); ++t) {
    const double d = outputs(0, t) - y[t];
    error += d * d;
  }
  return error;
}

// ---------------------------------------------------------------------------------------------------------
// FittingExperiment

// The experiment's own scalar fields; the nested objects and name lists are read by their own readers.
template <typename V>
void visit(FittingExperiment& e, V&& v) {
  v("tau", e.tau, non_negative());
  v("scratch_basis", e.scratch_basis);
}

void FittingExperiment::validate() const {
  learner.validate("fitting.learner");
  network.validate("fitting.network");
  if (network.inputs != 1)
    throw ConfigError("fitting.network.inputs", std::to_string(network.inputs),
                      "the cosine is the one input: must be 1");
  samples.validate();
  check_fields(*this, "fitting");
  if (basis.empty() && targets.empty()) throw ConfigError("fitting.targets", "[]", "no function to learn");
  for (const auto& name : basis) fitting_target(name);
  for (const auto& name : targets) fitting_target(name);
}

nlohmann::json FittingExperiment::to_json() const {
  return {{"learner", learner.to_json()},
          {"network", network.to_json()},
          {"network_parameters", network.parameter_count()},
          {"samples", samples.to_json()},
          {"tau", double_to_json(tau)},
          {"basis", basis},
          {"targets", targets},
          {"scratch_basis", scratch_basis},
          {"epoch", "one generation of the optimiser"},
          {"task_seed", "IncrementalLearner::task_seed(trial seed, index in basis + targets)"}};
}

FittingExperiment FittingExperiment::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("fitting", j.dump(), "must be a JSON object");
  FittingExperiment e;
  // network_parameters, epoch and task_seed are what to_json() adds for a reader: accepted back, not read.
  read_fields(j, "fitting", e,
              {"learner", "network", "network_parameters", "samples", "basis", "targets", "epoch", "task_seed"});
  if (j.contains("learner")) e.learner = LearnerSettings::from_json(j["learner"], "fitting.learner");
  if (j.contains("network")) e.network = RecurrentNetworkSettings::from_json(j["network"], "fitting.network");
  if (j.contains("samples")) e.samples = FittingSamples::from_json(j["samples"]);
  if (j.contains("basis")) e.basis = read_names(j["basis"], "basis");
  if (j.contains("targets")) e.targets = read_names(j["targets"], "targets");
  e.validate();
  return e;
}

FunctionFitting FittingExperiment::objective() const {
  std::vector<std::string> all = basis;
  all.insert(all.end(), targets.begin(), targets.end());
  return FunctionFitting(all, samples);
}

// ---------------------------------------------------------------------------------------------------------
// Scenarios

nlohmann::json ScenarioResult::to_json(bool with_timings) const {
  nlohmann::json t = nlohmann::json::array();
  for (const auto& r : tasks) t.push_back(r.to_json(with_timings));
  nlohmann::json c = nlohmann::json::array();
  for (const auto& controller : controllers) c.push_back(controller.to_json());
  return {{"scenario", scenario}, {"seed", std::to_string(seed)}, {"tasks", t}, {"controllers", c}};
}

ScenarioResult ScenarioResult::from_json(const nlohmann::json& j) {
  ScenarioResult r;
  r.scenario = j.at("scenario").get<std::string>();
  r.seed = std::stoull(j.at("seed").get<std::string>());
  for (const auto& t : j.at("tasks")) r.tasks.push_back(TaskResult::from_json(t));
  for (const auto& c : j.at("controllers")) r.controllers.push_back(CompositionalController::from_json(c));
  return r;
}

nlohmann::json TrialState::to_json() const {
  return {
      {"done", done.to_json()}, {"current", current ? current->to_json() : nlohmann::json()}, {"finished", finished}};
}

TrialState TrialState::from_json(const nlohmann::json& j) {
  TrialState s;
  s.done = ScenarioResult::from_json(j.at("done"));
  if (!j.at("current").is_null()) s.current = TaskProgress::from_json(j["current"]);
  s.finished = j.at("finished").get<bool>();
  return s;
}

ScenarioResult fit_trial(const FittingExperiment& experiment, const std::string& scenario, Evaluator& evaluator,
                         std::uint64_t seed, const TrialOptions& options) {
  if (scenario != "scratch" && scenario != "pretrained")
    throw ConfigError("scenario", "'" + scenario + "'", "choose scratch or pretrained");
  experiment.validate();
  const bool scratch = scenario == "scratch";
  const FunctionFitting objective = experiment.objective();
  const RecurrentNetwork prototype(experiment.network);
  IncrementalLearner learner(experiment.learner, evaluator);
  if (options.callback) learner.on_generation(options.callback);

  // scratch: each target on a fresh controller (the basis too with scratch_basis); pretrained: all, in order.
  std::vector<std::size_t> order;
  for (std::size_t j = scratch && !experiment.scratch_basis ? experiment.basis.size() : 0; j < objective.task_count();
       ++j)
    order.push_back(j);

  TrialState state;
  state.done = {scenario, seed, {}, {}};
  if (options.resume) {
    state = *options.resume;
    const std::string trial = scenario + " trial of seed " + std::to_string(seed);
    if (state.done.scenario != scenario || state.done.seed != seed)
      throw StateError("the saved state is of the " + state.done.scenario + " trial of seed " +
                       std::to_string(state.done.seed) + ", not of the " + trial);
    const std::size_t n = state.done.tasks.size();
    if (n > order.size()) throw StateError(trial + ": more finished tasks saved than the experiment has");
    for (std::size_t i = 0; i < n; ++i)
      if (state.done.tasks[i].task != order[i])
        throw StateError(trial + ": finished task " + std::to_string(i) + " is not " + objective.task_name(order[i]));
    if (state.done.controllers.size() != (scratch ? n : (n > 0 ? 1 : 0)))
      throw StateError(trial + ": the saved controllers do not match the finished tasks");
    if (state.current && (n == order.size() || state.current->task != order[n]))
      throw StateError(trial + ": the task under way is not the next one");
    if (state.finished) return state.done;
  }

  if (options.save && options.save_every > 0)
    learner.on_state([&](std::size_t, std::size_t task, const RunResult& so_far, const Optimizer& optimizer) {
      if (so_far.generations % options.save_every != 0) return;
      state.current = TaskProgress{task, optimizer.save_state(), so_far};
      options.save(state);
    });

  for (std::size_t i = state.done.tasks.size(); i < order.size(); ++i) {
    const std::size_t j = order[i];
    CompositionalController controller =
        scratch || state.done.controllers.empty() ? CompositionalController(experiment.tau) : state.done.controllers[0];
    const std::uint64_t task_seed = IncrementalLearner::task_seed(seed, j);
    std::optional<TaskProgress> progress = std::move(state.current);
    state.current.reset();
    TaskResult result = progress ? learner.learn_task(controller, objective, j, prototype, task_seed, *progress)
                                 : learner.learn_task(controller, objective, j, prototype, task_seed);
    const bool stopped = result.stop_reason == StopReason::callback;
    state.current.reset();
    state.done.tasks.push_back(std::move(result));
    if (!scratch) state.done.controllers.clear();
    state.done.controllers.push_back(std::move(controller));
    state.finished = stopped || i + 1 == order.size();
    if (options.save) options.save(state);
    if (stopped) break;
  }
  if (!scratch && state.done.controllers.empty()) state.done.controllers.emplace_back(experiment.tau);
  return std::move(state.done);
}

ScenarioResult fit_scratch(const FittingExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                           const LearnerCallback& callback) {
  TrialOptions options;
  options.callback = callback;
  return fit_trial(experiment, "scratch", evaluator, seed, options);
}

ScenarioResult fit_pretrained(const FittingExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                              const LearnerCallback& callback) {
  TrialOptions options;
  options.callback = callback;
  return fit_trial(experiment, "pretrained", evaluator, seed, options);
}

std::vector<ScenarioResult> fit_trials(const FittingExperiment& experiment, const std::string& scenario,
                                       const std::vector<std::uint64_t>& seeds, int threads,
                                       const TrialCallback& callback) {
  return fit_trials(experiment, scenario, seeds, threads, callback, {});
}

std::vector<ScenarioResult> fit_trials(const FittingExperiment& experiment, const std::string& scenario,
                                       const std::vector<std::uint64_t>& seeds, int threads,
                                       const TrialCallback& callback, const TrialsCheckpointing& checkpointing) {
  if (scenario != "scratch" && scenario != "pretrained")
    throw ConfigError("scenario", "'" + scenario + "'", "choose scratch or pretrained");
  if (threads < 1) throw ConfigError("threads", std::to_string(threads), "must be at least 1");
  if (!checkpointing.resume.empty() && checkpointing.resume.size() != seeds.size())
    throw ConfigError("resume", std::to_string(checkpointing.resume.size()) + " trial states",
                      "expected one per seed (" + std::to_string(seeds.size()) + ")");
  experiment.validate();
  std::vector<ScenarioResult> results(seeds.size());
  std::vector<std::exception_ptr> errors(seeds.size());
  const auto n = static_cast<std::int64_t>(seeds.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    try {
      SerialEvaluator evaluator;
      const std::uint64_t seed = seeds[k];
      TrialOptions options;
      if (callback)
        options.callback = [&callback, seed](std::size_t row, std::size_t task, const GenerationRecord& r,
                                             const Optimizer& o) { return callback(seed, row, task, r, o); };
      if (!checkpointing.resume.empty() && checkpointing.resume[k]) options.resume = &*checkpointing.resume[k];
      if (checkpointing.save) {
        options.save_every = checkpointing.save_every;
        options.save = [&checkpointing, k](const TrialState& s) { checkpointing.save(k, s); };
      }
      results[k] = fit_trial(experiment, scenario, evaluator, seed, options);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  return results;
}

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

// ---------------------------------------------------------------------------------------------------------
// FitTask

FitTask::FitTask(const std::string& target, const nlohmann::json& settings) : target_(target) {
  const std::string owner = "fit:" + target;
  fitting_target(target);
  if (!settings.is_object()) throw ConfigError(owner, settings.dump(), "task settings must be a JSON object");
  static constexpr const char* kRegion[] = {"init_lower", "init_upper", "gating_init_lower", "gating_init_upper",
                                            "lower",      "upper",      "gating_lower",      "gating_upper"};
  reject_unknown_keys(settings, owner,
                      {"network", "samples", "tau", "pretrained", "init_lower", "init_upper", "gating_init_lower",
                       "gating_init_upper", "lower", "upper", "gating_lower", "gating_upper"});
  nlohmann::json region = nlohmann::json::object();
  for (const char* key : kRegion)
    if (settings.contains(key)) region[key] = settings[key];
  const LearnerSettings learner = LearnerSettings::from_json(region, owner);
  const RecurrentNetworkSettings network =
      RecurrentNetworkSettings::from_json(settings.value("network", nlohmann::json::object()), owner + ".network");
  if (network.inputs != 1)
    throw ConfigError(owner + ".network.inputs", std::to_string(network.inputs),
                      "the cosine is the one input: must be 1");
  const FittingSamples samples = FittingSamples::from_json(settings.value("samples", nlohmann::json::object()));

  CompositionalController controller;
  std::string pretrained;
  if (settings.contains("pretrained")) {
    if (!settings["pretrained"].is_string())
      throw ConfigError(owner + ".pretrained", settings["pretrained"].dump(), "must be the path of a saved controller");
    pretrained = settings["pretrained"].get<std::string>();
    if (settings.contains("tau"))
      throw ConfigError(owner + ".tau", settings["tau"].dump(), "a pretrained controller brings its own tau");
    controller = CompositionalController::load(pretrained);
  } else if (settings.contains("tau")) {
    if (!settings["tau"].is_number()) throw ConfigError(owner + ".tau", settings["tau"].dump(), "must be a number");
    controller = CompositionalController(settings["tau"].get<double>());
  }
  const RecurrentNetwork prototype(network);
  task_ =
      std::make_shared<const IncrementalTask>(controller, FunctionFitting({target}, samples), 0, prototype, learner);

  description_ = {{"name", name()},
                  {"network", network.to_json()},
                  {"samples", {{"steps", samples.steps}, {"period", samples.period}}}};
  const nlohmann::json resolved = learner.to_json();
  for (const char* key : kRegion) description_[key] = resolved[key];
  if (pretrained.empty())
    description_["tau"] = double_to_json(controller.tau());
  else
    description_["pretrained"] = pretrained;
}

std::vector<TaskInfo> fit_task_infos() {
  std::vector<TaskInfo> all;
  for (const auto& t : fitting_targets()) {
    const std::string name = t.name;
    all.push_back({"fit:" + name, "learn " + t.formula + " from a cosine as a new row of a compositional controller",
                   [name](const nlohmann::json& settings) -> std::unique_ptr<Task> {
                     return std::make_unique<FitTask>(name, settings);
                   }});
  }
  return all;
}

}  // namespace compctl
