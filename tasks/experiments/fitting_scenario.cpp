#include "fitting_scenario.hpp"

#include <compctl/core/error.hpp>
#include <optional>
#include <utility>

namespace compctl {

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
      // A stop request (the last call before run() throws Interrupted) saves the task under way at once.
      const bool stopping = so_far.stop_reason == StopReason::interrupted;
      if (so_far.generations % options.save_every != 0 && !stopping) return;
      state.current = TaskProgress{task, optimizer.save_state(), so_far};
      state.current->run.stop_reason = StopReason::none;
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

}  // namespace compctl
