#include "monolithic_baselines.hpp"

#include <chrono>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/optimizer_registry.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/core/run.hpp>
#include <stdexcept>

namespace compctl {
namespace {

constexpr std::uint64_t kSelectorSeedPurpose = 0x5e1ec7;

// The weights of one RNN scored on a list of tasks: the sum of output_loss(j, response to inputs_j).
class WeightsTask final : public Task {
 public:
  WeightsTask(std::string name, const OpenLoopObjective& objective, std::vector<std::size_t> tasks,
              std::vector<Eigen::MatrixXd> inputs, RecurrentNetworkSettings network, SearchSpace space)
      : name_(std::move(name)),
        objective_(objective.clone()),
        tasks_(std::move(tasks)),
        inputs_(std::make_shared<const std::vector<Eigen::MatrixXd>>(std::move(inputs))),
        network_(network),
        space_(std::move(space)) {}

  std::string name() const override { return name_; }
  SearchSpace search_space() const override { return space_; }
  ThreadSafety thread_safety() const override { return objective_->thread_safety(); }
  std::unique_ptr<Task> clone() const override {
    auto copy = std::make_unique<WeightsTask>(*this);
    if (objective_->thread_safety() != ThreadSafety::constant) copy->objective_ = objective_->clone();
    return copy;
  }
  nlohmann::json describe() const override {
    return {{"name", name_}, {"network", network_.network_settings().to_json()}, {"objective", open()->describe()}};
  }
  double evaluate(const Genotype& x, const EvalContext&) const override {
    if (x.size() != network_.parameter_count())
      throw std::invalid_argument(name_ + ": genotype of dimension " + std::to_string(x.size()) + ", expected " +
                                  std::to_string(network_.parameter_count()));
    double total = 0.0;
    for (std::size_t i = 0; i < tasks_.size(); ++i) total += loss(x, i);
    return total;
  }
  // The loss on the i-th task of the list.
  double loss(const Eigen::Ref<const Eigen::VectorXd>& x, std::size_t i) const {
    const Eigen::MatrixXd& in = (*inputs_)[i];
    static thread_local std::vector<double> out, state;
    out.resize(static_cast<std::size_t>(network_.output_size() * in.cols()));
    state.resize(static_cast<std::size_t>(network_.state_size()));
    Eigen::Map<Eigen::MatrixXd> o(out.data(), network_.output_size(), in.cols());
    Eigen::Map<Eigen::VectorXd> s(state.data(), network_.state_size());
    network_.respond(x, in, o, s);
    return open()->output_loss(tasks_[i], o);
  }

 private:
  const OpenLoopObjective* open() const { return objective_->open_loop(); }

  std::string name_;
  std::shared_ptr<const ControllerObjective> objective_;
  std::vector<std::size_t> tasks_;
  std::shared_ptr<const std::vector<Eigen::MatrixXd>> inputs_;
  RecurrentNetwork network_;
  SearchSpace space_;
};

SearchSpace weight_space(Eigen::Index n, const LearnerSettings& s) {
  return {Eigen::VectorXd::Constant(n, s.lower), Eigen::VectorXd::Constant(n, s.upper),
          Eigen::VectorXd::Constant(n, s.init_lower), Eigen::VectorXd::Constant(n, s.init_upper)};
}

// A start box of half-width r around w, inside the bounds.
SearchSpace around(const Eigen::VectorXd& w, double r, const LearnerSettings& s) {
  SearchSpace space = weight_space(w.size(), s);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    space.init_lower[i] = std::max(w[i] - r, s.lower);
    space.init_upper[i] = std::min(w[i] + r, s.upper);
  }
  return space;
}

struct Trained {
  RunResult run;
  nlohmann::json optimizer;
};

Trained train(const Task& task, const LearnerSettings& s, Evaluator& evaluator, std::uint64_t seed, Budget budget,
              std::vector<GenerationCallback> callbacks) {
  const std::unique_ptr<Optimizer> optimizer =
      make_optimizer(s.optimizer, task.search_space(), s.optimizer_parameters, seed);
  RunOptions options;
  options.budget = budget;
  options.record_history = s.record_history;
  options.callbacks = std::move(callbacks);
  Trained t{run(*optimizer, task, evaluator, options),
            {{"name", optimizer->name()}, {"parameters", optimizer->parameters()}}};
  if (t.run.best.x.size() == 0) throw std::runtime_error(task.name() + ": no evaluation gave a finite loss");
  return t;
}

void check_objective(const OpenLoopObjective& objective) {
  for (std::size_t j = 0; j < objective.task_count(); ++j)
    if (objective.inputs(j).rows() != objective.inputs(0).rows())
      throw ConfigError("objective", objective.task_name(j), "every task must have the same number of inputs");
}

}  // namespace

Eigen::Index compositional_parameter_count(Eigen::Index sub_parameters, std::size_t tasks) {
  const auto n = static_cast<Eigen::Index>(tasks);
  return n * sub_parameters + n * (n + 1) / 2;
}

template <typename V>
void visit(MonolithicSettings& s, V&& v) {
  v("sequential_neurons", s.sequential_neurons, between(1, 4096));
  v("selector_neurons", s.selector_neurons, between(1, 4096));
  v("finetune_radius", s.finetune_radius, positive());
  v("joint_max_epochs", s.joint_max_epochs);
}

void MonolithicSettings::validate() const {
  learner.validate("baselines.learner");
  check_fields(*this, "baselines");
}

nlohmann::json MonolithicSettings::to_json() const {
  nlohmann::json j = fields_to_json(*this);
  j["learner"] = learner.to_json();
  return j;
}

MonolithicSettings MonolithicSettings::from_json(const nlohmann::json& j) {
  MonolithicSettings s;
  read_fields(j, "baselines", s, {"learner"});
  if (j.is_object() && j.contains("learner")) s.learner = LearnerSettings::from_json(j["learner"], "baselines.learner");
  s.validate();
  return s;
}

nlohmann::json SequentialBaselineResult::to_json(bool with_timings) const {
  nlohmann::json t = nlohmann::json::array();
  for (const auto& r : tasks) t.push_back(r.to_json(with_timings));
  return {{"method", "sequential"},
          {"network", network.to_json()},
          {"parameter_count", parameter_count},
          {"tasks", t},
          {"errors", matrix_to_json(errors)},
          {"weights", vector_to_json(weights)}};
}

nlohmann::json SelectorBaselineResult::to_json(bool with_timings) const {
  nlohmann::json o = nlohmann::json::array();
  for (const auto& m : outputs) o.push_back(matrix_to_json(m));
  return {{"method", "selector"},
          {"network", network.to_json()},
          {"parameter_count", parameter_count},
          {"training", training.to_json(with_timings)},
          {"errors", vector_to_json(errors)},
          {"reached_threshold", reached_threshold},
          {"outputs", o},
          {"weights", vector_to_json(weights)}};
}

Eigen::MatrixXd selector_inputs(const OpenLoopObjective& objective, std::size_t task) {
  const Eigen::MatrixXd& in = objective.inputs(task);
  const auto n = static_cast<Eigen::Index>(objective.task_count());
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(in.rows() + n, in.cols());
  x.topRows(in.rows()) = in;
  x.row(in.rows() + static_cast<Eigen::Index>(task)).setOnes();
  return x;
}

SequentialBaselineResult train_sequential_baseline(const OpenLoopObjective& objective,
                                                   const MonolithicSettings& settings, Evaluator& evaluator,
                                                   std::uint64_t seed, const LearnerCallback& callback) {
  settings.validate();
  check_objective(objective);
  const std::size_t n = objective.task_count();
  SequentialBaselineResult result;
  result.network = {settings.sequential_neurons, static_cast<int>(objective.inputs(0).rows()), 1};
  const RecurrentNetwork net(result.network);
  result.parameter_count = net.parameter_count();
  result.errors = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  // One task per objective task, so that the errors on every task can be measured after each stage.
  std::vector<std::size_t> all(n);
  std::vector<Eigen::MatrixXd> inputs;
  for (std::size_t j = 0; j < n; ++j) {
    all[j] = j;
    inputs.push_back(objective.inputs(j));
  }
  const WeightsTask scorer("sequential", objective, all, inputs, result.network,
                           weight_space(net.parameter_count(), settings.learner));

  Eigen::VectorXd weights;
  for (std::size_t j = 0; j < n; ++j) {
    const auto start = std::chrono::steady_clock::now();
    const SearchSpace space = j == 0 ? weight_space(net.parameter_count(), settings.learner)
                                     : around(weights, settings.finetune_radius, settings.learner);
    const WeightsTask task("sequential:" + objective.task_name(j), objective, {j}, {objective.inputs(j)},
                           result.network, space);
    Budget budget;
    budget.max_generations = settings.learner.max_epochs;
    budget.target = settings.learner.threshold;
    std::vector<GenerationCallback> callbacks;
    if (callback)
      callbacks.push_back(
          [&callback, j](const GenerationRecord& r, const Optimizer& o) { return callback(0, j, r, o); });
    const std::uint64_t task_seed = IncrementalLearner::task_seed(seed, j);
    Trained t = train(task, settings.learner, evaluator, task_seed, budget, std::move(callbacks));
    weights = t.run.best.x;

    TaskResult r;
    r.row = 0;
    r.task = j;
    r.name = objective.task_name(j);
    r.seed = task_seed;
    r.epochs = t.run.generations;
    r.evaluations = t.run.evaluations;
    r.error = t.run.best.fitness;
    r.reached_threshold = settings.learner.threshold && r.error <= *settings.learner.threshold;
    r.stop_reason = t.run.stop_reason;
    RecurrentNetwork trained(result.network);
    trained.set_parameters(weights);
    r.outputs = trained.response(objective.inputs(j));
    r.optimizer = t.optimizer;
    r.history = std::move(t.run.history);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (std::size_t i = 0; i < n; ++i)
      result.errors(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i)) = scorer.loss(weights, i);
    const bool stopped = r.stop_reason == StopReason::callback;
    result.tasks.push_back(std::move(r));
    if (stopped) break;
  }
  result.weights = weights;
  return result;
}

SelectorBaselineResult train_selector_baseline(const OpenLoopObjective& objective, const MonolithicSettings& settings,
                                               Evaluator& evaluator, std::uint64_t seed,
                                               const LearnerCallback& callback) {
  settings.validate();
  check_objective(objective);
  const std::size_t n = objective.task_count();
  const auto start = std::chrono::steady_clock::now();
  SelectorBaselineResult result;
  result.network = {settings.selector_neurons,
                    static_cast<int>(objective.inputs(0).rows() + static_cast<Eigen::Index>(n)), 1};
  const RecurrentNetwork net(result.network);
  result.parameter_count = net.parameter_count();
  std::vector<std::size_t> all(n);
  std::vector<Eigen::MatrixXd> inputs;
  for (std::size_t j = 0; j < n; ++j) {
    all[j] = j;
    inputs.push_back(selector_inputs(objective, j));
  }
  const WeightsTask task("selector", objective, all, inputs, result.network,
                         weight_space(net.parameter_count(), settings.learner));

  // The threshold applies to every task, not to the sum: a callback checks the best weights whenever they
  // improve, and stops the run once every task is below it.
  Budget budget;
  budget.max_generations = settings.joint_max_epochs ? settings.joint_max_epochs : settings.learner.max_epochs * n;
  if (budget.max_generations == 0) budget.target = settings.learner.threshold.value_or(0.0) * static_cast<double>(n);
  bool all_reached = false;
  double checked = std::numeric_limits<double>::infinity();
  std::vector<GenerationCallback> callbacks;
  if (settings.learner.threshold) {
    const double threshold = *settings.learner.threshold;
    callbacks.push_back([&, threshold](const GenerationRecord&, const Optimizer& o) {
      if (!(o.best().fitness < checked)) return true;
      checked = o.best().fitness;
      all_reached = true;
      for (std::size_t i = 0; i < n && all_reached; ++i) all_reached = task.loss(o.best().x, i) <= threshold;
      return !all_reached;
    });
  }
  if (callback)
    callbacks.push_back([&callback, n](const GenerationRecord& r, const Optimizer& o) { return callback(0, n, r, o); });
  const std::uint64_t selector_seed = Rng::stream(seed, kSelectorSeedPurpose, 0).next();
  Trained t = train(task, settings.learner, evaluator, selector_seed, budget, std::move(callbacks));
  result.weights = t.run.best.x;
  result.errors.resize(static_cast<Eigen::Index>(n));
  RecurrentNetwork trained(result.network);
  trained.set_parameters(result.weights);
  for (std::size_t j = 0; j < n; ++j) {
    result.errors[static_cast<Eigen::Index>(j)] = task.loss(result.weights, j);
    result.outputs.push_back(trained.response(inputs[j]));
  }
  result.reached_threshold = settings.learner.threshold && (result.errors.array() <= *settings.learner.threshold).all();

  TaskResult& r = result.training;
  r.row = 0;
  r.task = n;
  r.name = "selector";
  r.seed = selector_seed;
  r.epochs = t.run.generations;
  r.evaluations = t.run.evaluations;
  r.error = t.run.best.fitness;
  r.reached_threshold = result.reached_threshold;
  r.stop_reason =
      all_reached && t.run.stop_reason == StopReason::callback ? StopReason::target_reached : t.run.stop_reason;
  r.optimizer = t.optimizer;
  r.history = std::move(t.run.history);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

nlohmann::json ForgettingTable::to_json() const {
  nlohmann::json r = nlohmann::json::array();
  for (const auto& row : rows)
    r.push_back({{"method", row.method},
                 {"parameters", row.parameters},
                 {"when_learnt", vector_to_json(row.when_learnt)},
                 {"after_all", vector_to_json(row.after_all)}});
  return {{"tasks", tasks}, {"rows", r}};
}

ForgettingTable forgetting_table(const OpenLoopObjective& objective, const CompositionalController& controller,
                                 const std::vector<TaskResult>& compositional,
                                 const SequentialBaselineResult& sequential, const SelectorBaselineResult& selector) {
  const std::size_t n = objective.task_count();
  const auto m = static_cast<Eigen::Index>(n);
  if (compositional.size() != n || sequential.tasks.size() != n || selector.errors.size() != m)
    throw ConfigError("forgetting_table",
                      std::to_string(compositional.size()) + "/" + std::to_string(sequential.tasks.size()) + "/" +
                          std::to_string(selector.errors.size()) + " tasks",
                      "every method must have trained all " + std::to_string(n) + " tasks of the objective");
  ForgettingTable table;
  for (std::size_t j = 0; j < n; ++j) table.tasks.push_back(objective.task_name(j));

  ForgettingTable::Row comp{"compositional", 0, Eigen::VectorXd(m), Eigen::VectorXd(m)};
  for (std::size_t j = 0; j < n; ++j) {
    const TaskResult& r = compositional[j];
    comp.when_learnt[static_cast<Eigen::Index>(j)] = r.error;
    comp.after_all[static_cast<Eigen::Index>(j)] = objective.loss(controller, r.row, r.task);
  }
  Eigen::Index total = 0;
  for (std::size_t s = 0; s < controller.task_count(); ++s)
    total += controller.sub_controller(s).parameter_count() + static_cast<Eigen::Index>(s + 1);
  comp.parameters = total;
  table.rows.push_back(comp);

  ForgettingTable::Row seq{"sequential", sequential.parameter_count, Eigen::VectorXd(m),
                           sequential.errors.row(m - 1).transpose()};
  for (Eigen::Index j = 0; j < m; ++j) seq.when_learnt[j] = sequential.errors(j, j);
  table.rows.push_back(seq);
  table.rows.push_back({"selector", selector.parameter_count, selector.errors, selector.errors});
  return table;
}

}  // namespace compctl
