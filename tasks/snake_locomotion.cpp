#include "snake_locomotion.hpp"

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <initializer_list>
#include <limits>
#include <stdexcept>

#include "snake_settings_json.hpp"

namespace compctl {
namespace {

std::string indexed(const char* name, std::size_t i) {
  std::string s = name;
  s += '[';
  s += std::to_string(i);
  s += ']';
  return s;
}

nlohmann::json style_names(const std::vector<SnakeStyle>& styles) {
  nlohmann::json names = nlohmann::json::array();
  for (SnakeStyle s : styles) names.push_back(to_string(s));
  return names;
}

nlohmann::json points_json(const std::vector<Vec2>& points) {
  nlohmann::json a = nlohmann::json::array();
  for (const Vec2& p : points) a.push_back({p.x, p.y});
  return a;
}

// Top-level fields carry no owner prefix ("styles", "tau"), as the nested objects name theirs ("snake.").
void reject_unknown(const nlohmann::json& j, std::initializer_list<const char*> known) {
  for (const auto& [key, value] : j.items()) {
    bool found = false;
    for (const char* k : known) found = found || key == k;
    if (found) continue;
    std::string list;
    for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    throw ConfigError(key, value.dump(), "unknown setting; known: " + list);
  }
}

// A table the episode can run: finite, amplitudes >= 0. Mixing finite genes always gives one.
bool runnable(const double* values, Eigen::Index joints) {
  for (Eigen::Index i = 0; i < 2 * joints; ++i)
    if (!std::isfinite(values[i]) || (i < joints && values[i] < 0.0)) return false;
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// SnakeLocomotionSettings

std::vector<SnakeStyle> parse_snake_styles(const std::vector<std::string>& names, const std::string& field) {
  std::vector<SnakeStyle> styles;
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      styles.push_back(parse_snake_style(names[i]));
    } catch (const ConfigError&) {
      throw ConfigError(field, "'" + names[i] + "'", "must be straight, left or right");
    }
  }
  return styles;
}

void SnakeLocomotionSettings::validate() const {
  validate_snake_definition(snake);
  cpg.validate();
  episode.validate();
  table.validate();
  if (styles.empty()) throw ConfigError("styles", "[]", "at least one style is needed");
  for (std::size_t i = 0; i < styles.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (styles[i] == styles[j])
        throw ConfigError("styles", style_names(styles).dump(),
                          "names '" + to_string(styles[i]) + "' twice; each style is one row, named after it");
}

nlohmann::json SnakeLocomotionSettings::to_json() const {
  return {{"snake", compctl::to_json(snake)},
          {"cpg", compctl::to_json(cpg)},
          {"episode", compctl::to_json(episode)},
          {"table", compctl::to_json(table)},
          {"styles", style_names(styles)}};
}

SnakeLocomotionSettings SnakeLocomotionSettings::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("locomotion", j.dump(), "must be a JSON object");
  reject_unknown(j, {"snake", "cpg", "episode", "table", "styles"});
  SnakeLocomotionSettings s;
  if (j.contains("snake")) s.snake = snake_definition_from_json(j["snake"]);
  if (j.contains("cpg")) s.cpg = cpg_settings_from_json(j["cpg"]);
  if (j.contains("episode")) s.episode = snake_episode_settings_from_json(j["episode"]);
  if (j.contains("table")) s.table = cpg_table_range_from_json(j["table"]);
  if (j.contains("styles")) {
    const nlohmann::json& a = j["styles"];
    if (!a.is_array()) throw ConfigError("styles", a.dump(), "must be an array of style names");
    s.styles.clear();
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) throw ConfigError(indexed("styles", i), a[i].dump(), "must be straight, left or right");
      s.styles.push_back(parse_snake_styles({a[i].get<std::string>()}, indexed("styles", i)).front());
    }
  }
  s.validate();
  return s;
}

TableSubController SnakeLocomotionSettings::prototype() const {
  const int n = snake.joint_count();
  TableDecode decode;
  decode.segments.push_back(TableSegment{n, TableTransform::logistic, table.amplitude_max, 0.0});
  decode.segments.push_back(TableSegment{n, TableTransform::tanh, table.offset_max, 0.0});
  return TableSubController(std::move(decode), 0);
}

// ---------------------------------------------------------------------------------------------------------
// SnakeLocomotion

SnakeLocomotion::SnakeLocomotion(SnakeLocomotionSettings settings) : settings_(std::move(settings)), inputs_(0, 1) {
  settings_.validate();
}

SnakeStyle SnakeLocomotion::style(std::size_t task) const {
  if (task >= settings_.styles.size())
    throw ConfigError("task", std::to_string(task),
                      "the objective has " + std::to_string(settings_.styles.size()) + " styles");
  return settings_.styles[task];
}

std::string SnakeLocomotion::task_name(std::size_t task) const { return to_string(style(task)); }

nlohmann::json SnakeLocomotion::describe() const {
  nlohmann::json j = settings_.to_json();
  j["name"] = "snake-locomotion";
  j["sub_controller"] = {{"kind", "table"}, {"settings", settings_.prototype().settings()}};
  j["mixing"] = "table_k = sum_{s <= k} w_ks table_s of the decoded tables, w_k = softmax(tau g_k) (eq. 1, 3)";
  j["loss"] = "-reward of one episode of the task's style driven by the mixed table";
  return j;
}

double SnakeLocomotion::output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const {
  const SnakeStyle s = style(task);
  const Eigen::Index joints = settings_.snake.joint_count();
  if (outputs.rows() != 2 * joints || outputs.cols() != 1)
    throw ConfigError("outputs", std::to_string(outputs.rows()) + "x" + std::to_string(outputs.cols()),
                      "expected the mixed table, " + std::to_string(2 * joints) + "x1 (amplitudes, then offsets)");
  const double* values = outputs.data();
  if (!runnable(values, joints)) return std::numeric_limits<double>::quiet_NaN();
  SnakeEpisodeSettings quick = settings_.episode;
  quick.record_trajectories = false;
  const auto n = static_cast<std::size_t>(joints);
  return -run_snake_episode(settings_.snake, settings_.cpg, quick, std::span<const double>(values, n),
                            std::span<const double>(values + n, n), s)
              .reward;
}

void SnakeLocomotion::check_controller(const CompositionalController& controller) const {
  const Eigen::Index outputs = 2 * settings_.snake.joint_count();
  for (std::size_t k = 0; k < controller.task_count(); ++k) {
    const SubController& sub = controller.sub_controller(k);
    std::string field = "'";
    field += indexed("tasks", k);
    field += ".sub_controller': ";
    if (sub.input_size() != 0)
      throw StateError(field + "takes " + std::to_string(sub.input_size()) +
                       " inputs; a snake sub-controller takes none (it is a table)");
    if (sub.output_size() != outputs)
      throw StateError(field + "gives " + std::to_string(sub.output_size()) + " outputs; this snake needs " +
                       std::to_string(outputs) + " (amplitudes, then offsets, one per joint)");
  }
}

CpgTable SnakeLocomotion::mixed_table(const CompositionalController& controller, std::size_t row) const {
  if (row >= controller.task_count())
    throw ConfigError("row", std::to_string(row),
                      "the controller has " + std::to_string(controller.task_count()) + " rows");
  check_controller(controller);
  Eigen::MatrixXd out(controller.output_size(), 1);
  controller.respond(row, inputs_, out);
  const auto n = static_cast<std::size_t>(settings_.snake.joint_count());
  CpgTable table;
  table.amplitudes.assign(out.data(), out.data() + n);
  table.offsets.assign(out.data() + n, out.data() + 2 * n);
  return table;
}

SnakeEpisodeResult SnakeLocomotion::episode(const CompositionalController& controller, std::size_t row,
                                            SnakeStyle s) const {
  const CpgTable table = mixed_table(controller, row);
  std::vector<double> values = table.amplitudes;
  values.insert(values.end(), table.offsets.begin(), table.offsets.end());
  if (!runnable(values.data(), settings_.snake.joint_count()))
    throw std::invalid_argument("snake controller row " + std::to_string(row) +
                                ": the mixed table has a non-finite value or a negative amplitude");
  SnakeEpisodeSettings recorded = settings_.episode;
  recorded.record_trajectories = true;
  return run_snake_episode(settings_.snake, settings_.cpg, recorded, table, s);
}

// ---------------------------------------------------------------------------------------------------------
// SnakeExperiment

LearnerSettings SnakeExperiment::default_learner() {
  LearnerSettings s;
  s.optimizer = "rbm-es";
  s.threshold.reset();
  s.max_epochs = 0;
  s.max_evaluations = 600;
  s.init_lower = -2.0;
  s.init_upper = 2.0;
  s.record_history = true;
  return s;
}

void SnakeExperiment::validate() const {
  locomotion.validate();
  learner.validate("learner");
  if (!std::isfinite(tau) || tau < 0.0) throw ConfigError("tau", value_text(tau), "must be finite and >= 0");
}

nlohmann::json SnakeExperiment::to_json() const {
  nlohmann::json j = locomotion.to_json();
  j["learner"] = learner.to_json();
  j["tau"] = double_to_json(tau);
  j["episode_budget"] = "learner.max_evaluations episodes per style (one evaluation = one episode)";
  j["task_seed"] = "IncrementalLearner::task_seed(seed, index in styles)";
  j["initial_regions"] =
      "table genes uniform in [learner.init_lower, learner.init_upper], gating coefficients in "
      "[learner.gating_init_lower, learner.gating_init_upper]";
  return j;
}

SnakeExperiment SnakeExperiment::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("snake settings", j.dump(), "must be a JSON object");
  reject_unknown(j, {"snake", "cpg", "episode", "table", "styles", "learner", "tau", "episode_budget", "task_seed",
                     "initial_regions"});
  SnakeExperiment e;
  nlohmann::json locomotion = nlohmann::json::object();
  for (const char* key : {"snake", "cpg", "episode", "table", "styles"})
    if (j.contains(key)) locomotion[key] = j[key];
  e.locomotion = SnakeLocomotionSettings::from_json(locomotion);
  if (j.contains("learner")) {
    const nlohmann::json& overrides = j["learner"];
    if (!overrides.is_object()) throw ConfigError("learner", overrides.dump(), "must be a JSON object");
    // LearnerSettings reads over its own defaults; the snake's differ, so they go in first.
    nlohmann::json merged = default_learner().to_json();
    for (const auto& [key, value] : overrides.items()) merged[key] = value;
    e.learner = LearnerSettings::from_json(merged, "learner");
  }
  if (j.contains("tau")) {
    if (!j["tau"].is_number()) throw ConfigError("tau", j["tau"].dump(), "must be a number");
    e.tau = j["tau"].get<double>();
  }
  e.validate();
  return e;
}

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
  return {{"style", to_string(style)},
          {"row", training.row},
          {"reward", double_to_json(episode.reward)},
          {"distance", double_to_json(episode.distance)},
          {"side", double_to_json(episode.side)},
          {"forward", double_to_json(episode.forward)},
          {"heading_degrees", double_to_json(episode.heading_degrees)},
          {"steps", episode.steps},
          {"turn_reached", episode.turn_reached},
          {"episodes", training.evaluations},
          {"epochs", training.epochs},
          {"gating_weights", vector_to_json(training.gating_weights)},
          {"gating_coefficients", vector_to_json(training.gating_coefficients)},
          {"mixed_table", table},
          {"head_trajectory", points_json(episode.head_trajectory)},
          {"centre_of_mass_trajectory", points_json(episode.centre_of_mass_trajectory)},
          {"reward_after_all", double_to_json(reward_after_all)},
          {"training", training.to_json(with_timings)}};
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
      if (so_far.generations % options.save_every != 0) return;
      state.current = TaskProgress{task, optimizer.save_state(), so_far};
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

nlohmann::json snake_controller_json(const CompositionalController& controller,
                                     const SnakeLocomotionSettings& settings) {
  nlohmann::json j = controller.to_json();
  j["snake_locomotion"] = settings.to_json();
  return j;
}

}  // namespace compctl
