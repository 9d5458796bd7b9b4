#include "incremental_learner.hpp"

#include <chrono>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/optimizer_registry.hpp>
#include <compctl/core/rng.hpp>
#include <stdexcept>

#include <compctl/tasks/controllers/sub_controller_registry.hpp>

namespace compctl {
namespace {

// The purpose constant of the per-task seed streams (any fixed value; it only has to stay fixed).
constexpr std::uint64_t kTaskSeedPurpose = 0x1ea57a5c;

void check_region(const std::string& owner, const char* lo_name, double lo, double hi, double lower, double upper) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    throw ConfigError(owner + "." + lo_name, std::to_string(lo),
                      "the initial region must be finite and non-empty (upper end " + std::to_string(hi) + ")");
  if (!(lower < upper))
    throw ConfigError(owner + "." + lo_name, std::to_string(lower),
                      "the hard bounds must be non-empty (upper " + std::to_string(upper) + ")");
  if (lo < lower || hi > upper)
    throw ConfigError(owner + "." + lo_name, std::to_string(lo),
                      "the initial region must lie within the hard bounds [" + std::to_string(lower) + ", " +
                          std::to_string(upper) + "]");
}

// Per-thread working space of the open-loop fast path: grown once, then reused by every evaluation.
struct Workspace {
  std::vector<double> weights, state, sub_out, mixed;
  std::vector<const double*> parameters;
  std::vector<double*> outputs;
};

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// LearnerSettings

void LearnerSettings::validate(const std::string& owner) const {
  if (optimizer.empty()) throw ConfigError(owner + ".optimizer", "''", "an optimiser name is required");
  if (!optimizer_parameters.is_object())
    throw ConfigError(owner + ".optimizer_parameters", optimizer_parameters.dump(), "must be a JSON object");
  if (threshold && !std::isfinite(*threshold))
    throw ConfigError(owner + ".threshold", std::to_string(*threshold), "must be finite (or null for none)");
  if (max_epochs == 0 && max_evaluations == 0 && !threshold)
    throw ConfigError(owner + ".max_epochs", "0",
                      "with no max_evaluations and no threshold either, a task would never stop");
  check_region(owner, "init_lower", init_lower, init_upper, lower, upper);
  check_region(owner, "gating_init_lower", gating_init_lower, gating_init_upper, gating_lower, gating_upper);
}

// The settings' one field list (core/fields.hpp): JSON both ways (infinities as "inf"/"-inf"), unknown keys.
template <typename V>
void visit(LearnerSettings& s, V&& v) {
  v("optimizer", s.optimizer);
  v("optimizer_parameters", s.optimizer_parameters);
  v("threshold", s.threshold);
  v("max_epochs", s.max_epochs);
  v("max_evaluations", s.max_evaluations);
  v("init_lower", s.init_lower);
  v("init_upper", s.init_upper);
  v("gating_init_lower", s.gating_init_lower);
  v("gating_init_upper", s.gating_init_upper);
  v("lower", s.lower);
  v("upper", s.upper);
  v("gating_lower", s.gating_lower);
  v("gating_upper", s.gating_upper);
  v("record_history", s.record_history);
}

nlohmann::json LearnerSettings::to_json() const { return fields_to_json(*this); }

LearnerSettings LearnerSettings::from_json(const nlohmann::json& overrides, const std::string& owner) {
  if (!overrides.is_null() && !overrides.is_object())
    throw ConfigError(owner, overrides.dump(), "learner settings must be a JSON object");
  LearnerSettings s;
  read_fields(overrides, owner, s);
  s.validate(owner);
  return s;
}

// ---------------------------------------------------------------------------------------------------------
// IncrementalTask

IncrementalTask::IncrementalTask(const CompositionalController& frozen, const ControllerObjective& objective,
                                 std::size_t task, const SubController& prototype, const LearnerSettings& settings)
    : frozen_(std::make_shared<const CompositionalController>(frozen)),
      objective_(objective.clone()),
      prototype_(prototype.clone()),
      task_(task),
      row_(frozen.task_count()),
      settings_(settings) {
  settings_.validate();
  if (task >= objective.task_count())
    throw ConfigError("task", std::to_string(task),
                      "the objective has " + std::to_string(objective.task_count()) + " tasks");
  if (frozen.task_count() > 0 &&
      (prototype.input_size() != frozen.input_size() || prototype.output_size() != frozen.output_size()))
    throw ConfigError("prototype", prototype.kind(),
                      "its inputs and outputs differ from the frozen sub-controllers' (" +
                          std::to_string(frozen.input_size()) + "->" + std::to_string(frozen.output_size()) + ")");
  if (const OpenLoopObjective* open = objective_->open_loop()) {
    const Eigen::MatrixXd& in = open->inputs(task);
    if (in.rows() != prototype.input_size())
      throw ConfigError(
          "prototype", prototype.kind(),
          "takes " + std::to_string(prototype.input_size()) + " inputs, the task gives " + std::to_string(in.rows()));
    auto cache = std::make_shared<std::vector<Eigen::MatrixXd>>();
    for (std::size_t s = 0; s < row_; ++s) cache->push_back(frozen.sub_controller(s).response(in));
    frozen_outputs_ = std::move(cache);
  }
}

std::string IncrementalTask::name() const { return "incremental:" + objective_->task_name(task_); }

SearchSpace row_search_space(Eigen::Index parameters, std::size_t row, const LearnerSettings& s) {
  const Eigen::Index p = parameters;
  const auto g = static_cast<Eigen::Index>(row + 1);
  SearchSpace space;
  space.lower.resize(p + g);
  space.upper.resize(p + g);
  space.init_lower.resize(p + g);
  space.init_upper.resize(p + g);
  space.lower << Eigen::VectorXd::Constant(p, s.lower), Eigen::VectorXd::Constant(g, s.gating_lower);
  space.upper << Eigen::VectorXd::Constant(p, s.upper), Eigen::VectorXd::Constant(g, s.gating_upper);
  space.init_lower << Eigen::VectorXd::Constant(p, s.init_lower), Eigen::VectorXd::Constant(g, s.gating_init_lower);
  space.init_upper << Eigen::VectorXd::Constant(p, s.init_upper), Eigen::VectorXd::Constant(g, s.gating_init_upper);
  return space;
}

SearchSpace IncrementalTask::search_space() const {
  return row_search_space(prototype_->parameter_count(), row_, settings_);
}

double IncrementalTask::evaluate(const Genotype& x, const EvalContext& context) const {
  double fitness;
  evaluate_batch(std::span<const Genotype>(&x, 1), context, std::span<double>(&fitness, 1));
  return fitness;
}

void IncrementalTask::evaluate_batch(std::span<const Genotype> candidates, const EvalContext&,
                                     std::span<double> fitness) const {
  const Eigen::Index p = prototype_->parameter_count();
  const auto g = static_cast<Eigen::Index>(row_ + 1);
  for (const Genotype& x : candidates)
    if (x.size() != p + g)
      throw std::invalid_argument(name() + ": genotype of dimension " + std::to_string(x.size()) + ", expected " +
                                  std::to_string(p + g));
  const OpenLoopObjective* open = objective_->open_loop();
  if (!open) {
    for (std::size_t c = 0; c < candidates.size(); ++c) fitness[c] = evaluate_by_decoding(candidates[c]);
    return;
  }

  // The fast path: only the new sub-controllers run (together, when the kind has a batched kernel); the frozen
  // ones' outputs come from the cache. The arithmetic is that of CompositionalController::respond(): softmax,
  // then 0 + w_0 o_0 + ... + w_k o_k.
  const Eigen::MatrixXd& in = open->inputs(task_);
  const Eigen::Index rows = prototype_->output_size();
  const auto n = static_cast<std::size_t>(rows * in.cols());
  const std::size_t count = candidates.size();
  static thread_local Workspace ws;
  ws.weights.resize(static_cast<std::size_t>(g));
  ws.state.resize(static_cast<std::size_t>(prototype_->state_size()));
  ws.sub_out.resize(n * count);
  ws.mixed.resize(n);
  ws.parameters.resize(count);
  ws.outputs.resize(count);
  for (std::size_t c = 0; c < count; ++c) {
    ws.parameters[c] = candidates[c].data();
    ws.outputs[c] = ws.sub_out.data() + c * n;
  }
  Eigen::Map<Eigen::VectorXd> state(ws.state.data(), prototype_->state_size());
  prototype_->respond_batch(ws.parameters.data(), count, in, ws.outputs.data(), state);
  Eigen::Map<Eigen::VectorXd> w(ws.weights.data(), g);
  const std::vector<Eigen::MatrixXd>& cache = *frozen_outputs_;
  double* mixed = ws.mixed.data();
  for (std::size_t c = 0; c < count; ++c) {
    gating_softmax(candidates[c].tail(g), frozen_->tau(), w);
    for (std::size_t i = 0; i < n; ++i) mixed[i] = 0.0;
    for (std::size_t s = 0; s < row_; ++s)
      accumulate_weighted(w[static_cast<Eigen::Index>(s)], cache[s].data(), mixed, static_cast<Eigen::Index>(n));
    accumulate_weighted(w[g - 1], ws.outputs[c], mixed, static_cast<Eigen::Index>(n));
    fitness[c] = open->output_loss(task_, Eigen::Map<const Eigen::MatrixXd>(mixed, rows, in.cols()));
  }
}

std::size_t IncrementalTask::batch_size() const { return objective_->open_loop() ? prototype_->batch_size() : 1; }

std::unique_ptr<Task> IncrementalTask::clone() const {
  auto copy = std::make_unique<IncrementalTask>(*this);
  // A basic objective holds scratch state of its own: each copy gets its own objective.
  if (objective_->thread_safety() != ThreadSafety::constant) copy->objective_ = objective_->clone();
  return copy;
}

nlohmann::json IncrementalTask::describe() const {
  return {{"name", name()},
          {"task", task_},
          {"row", row_},
          {"objective", objective_->describe()},
          {"prototype", {{"kind", prototype_->kind()}, {"settings", prototype_->settings()}}},
          {"tau", double_to_json(frozen_->tau())},
          {"learner", settings_.to_json()},
          {"frozen", frozen_->to_json()}};
}

CompositionalController IncrementalTask::decode(const Genotype& x) const {
  const Eigen::Index p = prototype_->parameter_count();
  const auto g = static_cast<Eigen::Index>(row_ + 1);
  if (x.size() != p + g)
    throw std::invalid_argument(name() + ": genotype of dimension " + std::to_string(x.size()) + ", expected " +
                                std::to_string(p + g));
  CompositionalController c(*frozen_);
  std::unique_ptr<SubController> sub = prototype_->clone();
  sub->set_parameters(x.head(p));
  c.add_task(std::move(sub), x.tail(g), objective_->task_name(task_));
  return c;
}

double IncrementalTask::evaluate_by_decoding(const Genotype& x) const {
  return objective_->loss(decode(x), row_, task_);
}

// ---------------------------------------------------------------------------------------------------------
// TaskResult

nlohmann::json TaskResult::to_json(bool with_timings) const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : history) rows.push_back(r.to_json(with_timings));
  nlohmann::json j = {{"row", row},
                      {"task", task},
                      {"name", name},
                      {"seed", std::to_string(seed)},
                      {"epochs", epochs},
                      {"evaluations", evaluations},
                      {"error", double_to_json(error)},
                      {"reached_threshold", reached_threshold},
                      {"stop_reason", stop_name(stop_reason)},
                      {"gating_coefficients", vector_to_json(gating_coefficients)},
                      {"gating_weights", vector_to_json(gating_weights)},
                      {"outputs", matrix_to_json(outputs)},
                      {"optimizer", optimizer},
                      {"history", rows}};
  if (with_timings) j["seconds"] = seconds;
  return j;
}

TaskResult TaskResult::from_json(const nlohmann::json& j) {
  TaskResult r;
  r.row = j.at("row").get<std::size_t>();
  r.task = j.at("task").get<std::size_t>();
  r.name = j.at("name").get<std::string>();
  r.seed = std::stoull(j.at("seed").get<std::string>());
  r.epochs = j.at("epochs").get<std::uint64_t>();
  r.evaluations = j.at("evaluations").get<std::uint64_t>();
  r.error = double_from_json(j.at("error"), "error");
  r.reached_threshold = j.at("reached_threshold").get<bool>();
  r.stop_reason = stop_from_name(j.at("stop_reason").get<std::string>());
  r.gating_coefficients = vector_from_json(j.at("gating_coefficients"), "gating_coefficients");
  r.gating_weights = vector_from_json(j.at("gating_weights"), "gating_weights");
  r.outputs = matrix_from_json(j.at("outputs"), "outputs");
  r.optimizer = j.at("optimizer");
  r.seconds = j.value("seconds", 0.0);
  for (const auto& row : j.at("history")) r.history.push_back(GenerationRecord::from_json(row));
  return r;
}

// ---------------------------------------------------------------------------------------------------------
// TaskProgress

nlohmann::json TaskProgress::to_json() const {
  return {{"task", task}, {"optimizer_state", optimizer_state}, {"run", run.to_json()}};
}

TaskProgress TaskProgress::from_json(const nlohmann::json& j) {
  TaskProgress p;
  p.task = j.at("task").get<std::size_t>();
  p.optimizer_state = j.at("optimizer_state");
  if (!p.optimizer_state.is_object()) throw StateError("'optimizer_state' must be an object");
  p.run = RunResult::from_json(j.at("run"));
  return p;
}

// ---------------------------------------------------------------------------------------------------------
// IncrementalLearner

IncrementalLearner::IncrementalLearner(LearnerSettings settings, Evaluator& evaluator)
    : settings_(std::move(settings)), evaluator_(&evaluator) {
  settings_.validate();
}

std::uint64_t IncrementalLearner::task_seed(std::uint64_t trial_seed, std::size_t task) {
  return Rng::stream(trial_seed, kTaskSeedPurpose, task).next();
}

TaskResult IncrementalLearner::learn_task(CompositionalController& controller, const ControllerObjective& objective,
                                          std::size_t task, const SubController& prototype, std::uint64_t seed) {
  return learn(controller, objective, task, prototype, seed, nullptr);
}

TaskResult IncrementalLearner::learn_task(CompositionalController& controller, const ControllerObjective& objective,
                                          std::size_t task, const SubController& prototype, std::uint64_t seed,
                                          const TaskProgress& progress) {
  return learn(controller, objective, task, prototype, seed, &progress);
}

TaskResult IncrementalLearner::learn(CompositionalController& controller, const ControllerObjective& objective,
                                     std::size_t task, const SubController& prototype, std::uint64_t seed,
                                     const TaskProgress* progress) {
  const auto start = std::chrono::steady_clock::now();
  const IncrementalTask problem(controller, objective, task, prototype, settings_);
  const std::unique_ptr<Optimizer> optimizer =
      make_optimizer(settings_.optimizer, problem.search_space(), settings_.optimizer_parameters, seed);

  RunOptions options;
  if (progress) {
    if (progress->task != task)
      throw StateError("the saved progress is of task " + std::to_string(progress->task) + ", not " +
                       std::to_string(task) + " (" + objective.task_name(task) + ")");
    optimizer->load_state(progress->optimizer_state);
    options.resume = progress->run;
  }
  options.budget.max_generations = settings_.max_epochs;
  options.budget.max_evaluations = settings_.max_evaluations;
  options.budget.target = settings_.threshold;
  options.record_history = settings_.record_history;
  const std::size_t row = problem.row();
  for (const auto& callback : callbacks_)
    options.callbacks.push_back([&callback, row, task](const GenerationRecord& record, const Optimizer& o) {
      return callback(row, task, record, o);
    });
  for (const auto& callback : state_callbacks_)
    options.state_callbacks.push_back(
        [&callback, row, task](const RunResult& so_far, const Optimizer& o) { callback(row, task, so_far, o); });
  RunResult run_result = run(*optimizer, problem, *evaluator_, options);
  if (run_result.best.x.size() == 0)
    throw std::runtime_error("learning task '" + objective.task_name(task) + "': no evaluation gave a finite loss");

  const Eigen::Index p = problem.sub_parameter_count();
  const auto g = static_cast<Eigen::Index>(row + 1);
  std::unique_ptr<SubController> sub = prototype.clone();
  sub->set_parameters(run_result.best.x.head(p));
  controller.add_task(std::move(sub), run_result.best.x.tail(g), objective.task_name(task));

  TaskResult r;
  r.row = row;
  r.task = task;
  r.name = objective.task_name(task);
  r.seed = seed;
  r.epochs = run_result.generations;
  r.evaluations = run_result.evaluations;
  r.error = run_result.best.fitness;
  r.reached_threshold = settings_.threshold && r.error <= *settings_.threshold;
  r.stop_reason = run_result.stop_reason;
  r.gating_coefficients = controller.gating_coefficients(row);
  r.gating_weights = controller.gating_weights(row).head(g);
  if (const OpenLoopObjective* open = objective.open_loop()) r.outputs = controller.response(row, open->inputs(task));
  r.optimizer = {{"name", optimizer->name()}, {"parameters", optimizer->parameters()}};
  r.history = std::move(run_result.history);
  r.seconds = (progress ? progress->run.seconds : 0.0) +
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

std::vector<TaskResult> IncrementalLearner::learn_tasks(CompositionalController& controller,
                                                        const ControllerObjective& objective,
                                                        const std::vector<std::size_t>& tasks,
                                                        const SubController& prototype, std::uint64_t trial_seed) {
  std::vector<TaskResult> results;
  for (std::size_t task : tasks) {
    results.push_back(learn_task(controller, objective, task, prototype, task_seed(trial_seed, task)));
    if (results.back().stop_reason == StopReason::callback) break;
  }
  return results;
}

std::vector<TaskResult> IncrementalLearner::learn_tasks(CompositionalController& controller,
                                                        const ControllerObjective& objective,
                                                        const SubController& prototype, std::uint64_t trial_seed) {
  std::vector<std::size_t> all(objective.task_count());
  for (std::size_t j = 0; j < all.size(); ++j) all[j] = j;
  return learn_tasks(controller, objective, all, prototype, trial_seed);
}

}  // namespace compctl
