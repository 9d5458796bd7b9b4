#include "snake_training.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <string>
#include <utility>

#include <compctl/tasks/snake_locomotion.hpp>

namespace compctl {
// ---------------------------------------------------------------------------------------------------------
// Results

nlohmann::json SnakeStyleResult::to_json(bool with_timings) const {
  nlohmann::json table = {{"amplitudes", nlohmann::json::array()}, {"offsets", nlohmann::json::array()}};
  if (training.outputs.size() > 0) {
    const Eigen::Index n = training.outputs.rows() / 2;
    for (Eigen::Index i = 0; i < n; ++i) {
      table["amplitudes"].push_back(double_to_json(training.outputs(i, 0)));
      table["offsets"].push_back(double_to_json(training.outputs(n + i, 0)));
    }
  }
  table["units"] = "rad";
  // The episode's own fields (the keys sort the same, so the file reads as before) and the training's.
  nlohmann::json j = compctl::to_json(episode);
  j["style"] = to_string(style);
  j["row"] = training.row;
  j["episodes"] = training.evaluations;
  j["epochs"] = training.epochs;
  j["gating_weights"] = vector_to_json(training.gating_weights);
  j["gating_coefficients"] = vector_to_json(training.gating_coefficients);
  j["mixed_table"] = table;
  j["reward_after_all"] = double_to_json(reward_after_all);
  j["training"] = training.to_json(with_timings);
  return j;
}

nlohmann::json SnakeTrainingResult::to_json(bool with_timings) const {
  nlohmann::json styles_json = nlohmann::json::array();
  nlohmann::json names = nlohmann::json::array();
  for (const auto& s : styles) {
    styles_json.push_back(s.to_json(with_timings));
    names.push_back(to_string(s.style));
  }
  return {{"seed", std::to_string(seed)},
          {"styles", styles_json},
          {"task_names", names},
          {"gating_table", matrix_to_json(controller.gating_table())}};
}

nlohmann::json SnakeTrainingState::to_json() const {
  nlohmann::json finished_styles = nlohmann::json::array();
  for (const TaskResult& t : done) finished_styles.push_back(t.to_json());
  return {{"seed", std::to_string(seed)},
          {"controller", controller.to_json()},
          {"done", finished_styles},
          {"current", current ? current->to_json() : nlohmann::json()},
          {"finished", finished}};
}

SnakeTrainingState SnakeTrainingState::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw StateError("a snake training state must be an object, got " + j.dump());
  SnakeTrainingState s;
  s.seed = std::stoull(j.at("seed").get<std::string>());
  s.controller = CompositionalController::from_json(j.at("controller"));
  const nlohmann::json& done = j.at("done");
  if (!done.is_array()) throw StateError("'done' must be an array of task results");
  for (const auto& t : done) s.done.push_back(TaskResult::from_json(t));
  if (!j.at("current").is_null()) s.current = TaskProgress::from_json(j["current"]);
  s.finished = j.at("finished").get<bool>();
  return s;
}

void SnakeTrainingState::check(const SnakeExperiment& experiment, std::uint64_t expected_seed) const {
  const SnakeLocomotion objective(experiment.locomotion);
  const std::string training = "the snake training of seed " + std::to_string(expected_seed);
  if (seed != expected_seed)
    throw StateError("the saved state is of the snake training of seed " + std::to_string(seed) + ", not of " +
                     training);
  const std::size_t n = done.size();
  if (n > objective.task_count())
    throw StateError(training + ": " + std::to_string(n) + " finished styles saved; the experiment has " +
                     std::to_string(objective.task_count()));
  if (controller.task_count() != n)
    throw StateError(training + ": the saved controller has " + std::to_string(controller.task_count()) + " rows for " +
                     std::to_string(n) + " finished styles");
  if (controller.tau() != experiment.tau)
    throw StateError(training + ": the saved controller's tau " + value_text(controller.tau()) + " is not " +
                     value_text(experiment.tau));
  for (std::size_t k = 0; k < n; ++k) {
    const std::string name = objective.task_name(k);
    if (done[k].task != k || done[k].row != k || done[k].name != name || controller.task_name(k) != name)
      throw StateError(training + ": finished style " + std::to_string(k) + " is not " + name);
  }
  objective.check_controller(controller);
  if (current && (n == objective.task_count() || current->task != n))
    throw StateError(training + ": the style under way is not the next one");
}

SnakeTrainingResult train_snake(const SnakeExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                                const LearnerCallback& callback) {
  SnakeTrainingOptions options;
  options.callback = callback;
  return train_snake(experiment, evaluator, seed, options);
}

SnakeTrainingResult train_snake(const SnakeExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                                const SnakeTrainingOptions& options) {
  experiment.validate();
  const SnakeLocomotion objective(experiment.locomotion);
  const TableSubController prototype = experiment.locomotion.prototype();
  IncrementalLearner learner(experiment.learner, evaluator);
  if (options.callback) learner.on_generation(options.callback);

  SnakeTrainingState state;
  state.seed = seed;
  state.controller = CompositionalController(experiment.tau);
  if (options.resume) {
    options.resume->check(experiment, seed);
    state = *options.resume;
  }
  SnakeTrainingResult result;
  result.seed = seed;
  // The finished styles' episodes, replayed on the saved rows (see SnakeTrainingState).
  for (const TaskResult& t : state.done) {
    SnakeStyleResult r;
    r.style = objective.style(t.task);
    r.training = t;
    r.episode = objective.episode(state.controller, t.row, r.style);
    result.styles.push_back(std::move(r));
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

  for (std::size_t j = state.done.size(); !state.finished && j < objective.task_count(); ++j) {
    // The state keeps the finished rows only until this style ends, so that a save part-way stays consistent.
    CompositionalController controller = state.controller;
    const std::optional<TaskProgress> progress = std::move(state.current);
    state.current.reset();
    const std::uint64_t task_seed = IncrementalLearner::task_seed(seed, j);
    SnakeStyleResult r;
    r.style = objective.style(j);
    r.training = progress ? learner.learn_task(controller, objective, j, prototype, task_seed, *progress)
                          : learner.learn_task(controller, objective, j, prototype, task_seed);
    // Replayed right after its own training, before any later row exists.
    r.episode = objective.episode(controller, r.training.row, r.style);
    const bool stopped = r.training.stop_reason == StopReason::callback;
    state.controller = std::move(controller);
    state.current.reset();
    state.done.push_back(r.training);
    state.finished = stopped || j + 1 == objective.task_count();
    result.styles.push_back(std::move(r));
    if (options.save) options.save(state);
  }
  result.controller = state.controller;
  // After the last row: every earlier row again, on the final controller.
  for (SnakeStyleResult& r : result.styles)
    r.reward_after_all = objective.episode(result.controller, r.training.row, r.style).reward;
  return result;
}

}  // namespace compctl
