#include <algorithm>
#include <chrono>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/studies/snake.hpp>
#include <compctl/tasks/experiments/snake_controller_file.hpp>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <compctl/studies/format.hpp>
#include <compctl/studies/output.hpp>
#include <compctl/studies/snake_figures.hpp>

namespace compctl {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

std::string name_of(const SnakeFieldNames& names, const std::string& key) { return names ? names(key) : key; }

// The reward mode, checked against its own field name, then written into the episode settings.
void apply_reward_mode(const std::optional<std::string>& mode, const std::string& field, nlohmann::json& locomotion) {
  if (!mode) return;
  try {
    parse_snake_reward_mode(*mode);
  } catch (const ConfigError&) {
    throw ConfigError(field, "'" + *mode + "'", "must be paper or forward");
  }
  if (!locomotion.contains("episode")) locomotion["episode"] = nlohmann::json::object();
  if (!locomotion["episode"].is_object())
    throw ConfigError("episode", locomotion["episode"].dump(), "must be a JSON object");
  locomotion["episode"]["reward_mode"] = *mode;
}

// A saved controller and the snake it was trained on: the file's own settings, laid under spec.snake and
// spec.reward_mode.
struct Loaded {
  std::string path;
  CompositionalController controller;
  SnakeLocomotion objective;
  bool stored = false;
};

Loaded load(const SnakePlaySpec& spec) {
  const std::string& path = spec.controller;
  nlohmann::json file;
  try {
    file = read_json_file(path);
  } catch (const ConfigError& e) {
    throw ConfigError(name_of(spec.names, "play"), "'" + path + "'", std::string("the controller file: ") + e.what());
  }
  CompositionalController controller;
  try {
    controller = CompositionalController::from_json(file);
  } catch (const StateError& e) {
    throw StateError(path + ": " + e.what());
  }
  nlohmann::json locomotion_json = nlohmann::json::object();
  const bool stored = file.contains("snake_locomotion");
  if (stored) {
    locomotion_json = file["snake_locomotion"];
    if (!locomotion_json.is_object())
      throw StateError(path + ": 'snake_locomotion' must be an object, got " + locomotion_json.dump());
  }
  // The stored settings first, so that a bad stored value is blamed on the file, not on the spec.
  try {
    SnakeLocomotionSettings::from_json(locomotion_json);
  } catch (const ConfigError& e) {
    throw StateError(path + ": 'snake_locomotion': " + e.what());
  }
  locomotion_json.merge_patch(spec.snake);
  apply_reward_mode(spec.reward_mode, name_of(spec.names, "reward_mode"), locomotion_json);
  SnakeLocomotion objective(SnakeLocomotionSettings::from_json(locomotion_json));
  try {
    objective.check_controller(controller);
  } catch (const StateError& e) {
    throw StateError(path + ": " + e.what() + " (not a controller of this snake)");
  }
  return {path, std::move(controller), std::move(objective), stored};
}

std::string row_names(const CompositionalController& controller) {
  std::string rows;
  for (std::size_t k = 0; k < controller.task_count(); ++k)
    rows += (rows.empty() ? "" : ", ") + controller.task_name(k);
  return rows.empty() ? "none" : rows;
}

// Every style a steered run may choose must have its row, checked before running (naming the field).
void require_rows(const std::string& field, const std::string& value, const Loaded& loaded,
                  const std::vector<SnakeStyle>& styles) {
  for (SnakeStyle s : styles) {
    bool found = false;
    for (std::size_t k = 0; k < loaded.controller.task_count(); ++k)
      found = found || loaded.controller.task_name(k) == to_string(s);
    if (!found)
      throw ConfigError(field, value,
                        loaded.path + " has no row for style '" + to_string(s) +
                            "' (its rows: " + row_names(loaded.controller) + ")");
  }
}

double blend_of(const SnakePlaySpec& spec) {
  const double blend = spec.blend.value_or(0.0);
  if (!(std::isfinite(blend) && blend >= 0.0 && blend <= 60.0))
    throw ConfigError(name_of(spec.names, "blend"), fixed_number(blend, 3), "must be between 0 and 60 seconds");
  return blend;
}

std::string switches_text(const SnakeSteeredRun& run) {
  std::string s = to_string(run.records.front().style);
  s += "@0";
  for (const SnakeSwitch& w : run.switches) {
    s += ' ';
    s += to_string(w.to);
    s += '@';
    s += fixed_number(w.time, 2);
  }
  return s;
}

// The result's common part: the controller, its settings and the report's first fields.
SnakePlayResult play_result(const char* stem, const char* command, const Loaded& loaded) {
  SnakePlayResult result;
  result.stem = stem;
  result.controller_file = loaded.path;
  result.stored = loaded.stored;
  result.controller = loaded.controller;
  result.settings = loaded.objective.settings();
  result.report = {{"command", command},
                   {"controller_file", loaded.path},
                   {"snake_locomotion", loaded.objective.settings().to_json()},
                   {"settings_from", loaded.stored ? "the controller file, then --snake and --reward-mode"
                                                   : "the defaults, then --snake and --reward-mode"}};
  return result;
}

SnakePlayResult play_style(const SnakePlaySpec& spec) {
  const std::string& style_name = *spec.style;
  SnakeStyle style = SnakeStyle::straight;
  try {
    style = parse_snake_style(style_name);
  } catch (const ConfigError&) {
    throw ConfigError(name_of(spec.names, "style"), "'" + style_name + "'", "must be straight, left or right");
  }
  const Loaded loaded = load(spec);
  const CompositionalController& controller = loaded.controller;
  std::size_t row = controller.task_count();
  for (std::size_t k = 0; k < controller.task_count() && row == controller.task_count(); ++k)
    if (controller.task_name(k) == style_name) row = k;
  if (row == controller.task_count())
    throw ConfigError(name_of(spec.names, "style"), "'" + style_name + "'",
                      loaded.path + " has no row for this style (its rows: " + row_names(controller) + ")");
  SnakeEpisodeResult episode;
  try {
    episode = loaded.objective.episode(controller, row, style);
  } catch (const std::invalid_argument& e) {
    throw StateError(loaded.path + ": 'tasks[" + std::to_string(row) + "]': " + e.what());
  }
  SnakePlayResult result = play_result("play", "snake --play", loaded);
  result.report["style"] = style_name;
  result.report["row"] = row;
  result.report["gating_weights"] = vector_to_json(controller.gating_weights(row));
  result.report["episode"] = to_json(episode);
  result.figure_title = style_name + " replayed from " + loaded.path + " (reward " + short_number(episode.reward) + ")";
  char text[1024];
  std::snprintf(text, sizeof text, "%-9s %9s %7s %7s %13s %6s\n%-9s %9s %7s %7s %13s %6d%s\n", "style", "reward",
                "d (m)", "s (m)", "heading (deg)", "steps", style_name.c_str(), fixed_number(episode.reward, 2).c_str(),
                fixed_number(episode.distance, 2).c_str(), fixed_number(episode.side, 2).c_str(),
                fixed_number(episode.heading_degrees, 1).c_str(), episode.steps,
                episode.turn_reached ? "  (turn limit reached)" : "");
  result.text = text;
  if (spec.replays) {
    // The same episode again, with the segment poses the page draws (the same bits: run_snake_style).
    result.page_title = style_name + " replayed from " + loaded.path;
    result.replays.push_back({style_name, run_snake_style(loaded.objective, controller, style,
                                                          loaded.objective.settings().episode.control_steps, true)});
  }
  result.episode = episode;
  return result;
}

SnakePlayResult play_schedule(const SnakePlaySpec& spec) {
  const std::string& text = *spec.schedule;
  const std::vector<SnakeScheduleEntry> schedule = parse_snake_schedule(text, name_of(spec.names, "schedule"));
  const double blend = blend_of(spec);
  const Loaded loaded = load(spec);
  std::vector<SnakeStyle> styles;
  for (const SnakeScheduleEntry& e : schedule) styles.push_back(e.style);
  require_rows(name_of(spec.names, "schedule"), nlohmann::json(text).dump(), loaded, styles);
  const SnakeSteeredRun run = run_snake_schedule(loaded.objective, loaded.controller, schedule, blend);

  SnakePlayResult result = play_result("schedule", "snake --play --schedule", loaded);
  nlohmann::json entries = nlohmann::json::array();
  for (const SnakeScheduleEntry& e : schedule)
    entries.push_back({{"style", to_string(e.style)}, {"duration", double_to_json(e.duration)}});
  result.report["schedule"] = entries;
  result.report["blend"] = double_to_json(blend);
  result.report["blend_rule"] =
      "linear in the gating weights over round(blend / control_step) control steps, from the row in use; the "
      "mixed table, linear in the weights, moves the same way";
  result.report["run"] = to_json(run, loaded.controller);
  result.figure_title = "schedule " + text + " (blend " + short_number(blend) + " s)";
  const SnakeSteeringRecord& end = run.records.back();
  char lines[2048];
  std::snprintf(lines, sizeof lines,
                "schedule %s, blend %s s: %d control steps (%s s)\nswitches: %s\nend: head (%s, %s) m, centre of "
                "mass (%s, %s) m, heading %s deg\n",
                text.c_str(), short_number(blend).c_str(), run.steps, fixed_number(end.time, 2).c_str(),
                switches_text(run).c_str(), fixed_number(end.head.x, 2).c_str(), fixed_number(end.head.y, 2).c_str(),
                fixed_number(end.centre_of_mass.x, 2).c_str(), fixed_number(end.centre_of_mass.y, 2).c_str(),
                fixed_number(end.heading * 180.0 / std::numbers::pi, 1).c_str());
  result.text = lines;
  if (spec.replays) {
    result.page_title = "schedule " + text;
    result.replays.push_back({"schedule", run});
  }
  result.run = run;
  return result;
}

// The goal and its rule from spec (angles given in degrees), checked.
SnakeGoal goal_of(const SnakePlaySpec& spec) {
  const std::string& text = *spec.goal;
  const std::string field = name_of(spec.names, "goto");
  const char* why = "must be X,Y in metres (the snake's initial frame: x forward, y left)";
  const auto comma = text.find(',');
  if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos)
    throw ConfigError(field, "'" + text + "'", why);
  auto coordinate = [&](const std::string& s) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) throw ConfigError(field, "'" + text + "'", why);
    return v;
  };
  SnakeGoal goal;
  goal.position = {coordinate(text.substr(0, comma)), coordinate(text.substr(comma + 1))};
  goal.radius = spec.goal_radius.value_or(goal.radius);
  goal.time_limit = spec.time_limit.value_or(goal.time_limit);
  goal.rule.turn_on = spec.turn_on.value_or(goal.rule.turn_on / kDegree) * kDegree;
  goal.rule.turn_off = spec.turn_off.value_or(goal.rule.turn_off / kDegree) * kDegree;
  const std::int64_t decide_every = spec.decide_every.value_or(1);
  if (decide_every < 1 || decide_every > 1000000)
    throw ConfigError(name_of(spec.names, "decide_every"), std::to_string(decide_every), "must be in [1, 1000000]");
  goal.rule.decision_steps = static_cast<int>(decide_every);
  goal.rule.max_turn = spec.max_turn.value_or(goal.rule.max_turn / kDegree) * kDegree;
  try {
    goal.validate();
  } catch (const ConfigError& e) {
    const std::map<std::string, std::string> fields = {{"goal.radius", "goal_radius"},
                                                       {"goal.time_limit", "time_limit"},
                                                       {"goal.turn_on", "turn_on"},
                                                       {"goal.turn_off", "turn_off"},
                                                       {"goal.max_turn", "max_turn"}};
    const auto it = fields.find(e.field());
    const std::string named = it == fields.end() ? field : name_of(spec.names, it->second);
    throw ConfigError(named, e.value(),
                      std::string(e.what()) + " (" + name_of(spec.names, "turn_on") + " and " +
                          name_of(spec.names, "turn_off") + " are in degrees)");
  }
  return goal;
}

SnakePlayResult play_goal(const SnakePlaySpec& spec) {
  SnakeGoal goal = goal_of(spec);
  const double escape = spec.escape_time.value_or(8.0);
  if (!(std::isfinite(escape) && escape > 0.0 && escape <= 3600.0))
    throw ConfigError(name_of(spec.names, "escape_time"), fixed_number(escape, 3), "must be in (0, 3600] seconds");
  const double blend = blend_of(spec);
  const Loaded loaded = load(spec);
  require_rows(name_of(spec.names, "goto"), nlohmann::json(*spec.goal).dump(), loaded,
               {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right});
  goal.rule.escape_steps =
      std::max(1, static_cast<int>(std::lround(escape / loaded.objective.settings().snake.control_step)));
  const SnakeSteeredRun run = run_snake_goal(loaded.objective, loaded.controller, goal, blend);

  SnakePlayResult result = play_result("goal", "snake --play --goto", loaded);
  result.report["blend"] = double_to_json(blend);
  result.report["rule"] =
      "bearing b = angle(goal - head) - angle(head - centre of mass), wrapped to (-pi, pi]; every decision_steps "
      "control steps: b > turn_on -> left, b < -turn_on -> right, |b| < turn_off -> straight, else keep; after "
      "turning more than max_turn in one turn, straight for escape_steps (a goal inside the turning circle)";
  result.report["run"] = to_json(run, loaded.controller);
  const SnakeSteeringRecord& end = run.records.back();
  const std::string where = "(" + short_number(goal.position.x) + ", " + short_number(goal.position.y) + ")";
  const std::string outcome = run.arrived ? "arrived at " + fixed_number(run.arrival_time, 2) + " s"
                                          : "not reached in " + fixed_number(end.time, 2) + " s";
  result.figure_title = "goal " + where + ": " + outcome;
  char lines[2048];
  std::snprintf(lines, sizeof lines,
                "goal %s m, radius %s m: %s\nswitches: %s\nend: head (%s, %s) m, %s m from the goal, heading %s deg\n",
                where.c_str(), short_number(goal.radius).c_str(), outcome.c_str(), switches_text(run).c_str(),
                fixed_number(end.head.x, 2).c_str(), fixed_number(end.head.y, 2).c_str(),
                fixed_number(run.final_goal_distance, 2).c_str(),
                fixed_number(end.heading * 180.0 / std::numbers::pi, 1).c_str());
  result.text = lines;
  if (spec.replays) {
    result.page_title = "goal " + where;
    result.replays.push_back({"goal " + where, run});
  }
  result.run = run;
  return result;
}

}  // namespace

SnakeExperiment plan_snake_study(const SnakeStudySpec& spec) {
  // The experiment: the defaults, then spec.experiment, then the spec's own fields.
  nlohmann::json experiment = spec.experiment;
  if (!experiment.is_object())
    throw ConfigError(name_of(spec.names, "snake"), experiment.dump(), "must be a JSON object");
  nlohmann::json learner = nlohmann::json::object();
  if (experiment.contains("learner")) {
    if (!experiment["learner"].is_object())
      throw ConfigError("learner", experiment["learner"].dump(), "must be a JSON object");
    learner = experiment["learner"];
  }
  if (spec.optimizer) learner["optimizer"] = *spec.optimizer;
  if (spec.optimizer_parameters) learner["optimizer_parameters"] = *spec.optimizer_parameters;
  if (spec.episodes) {
    if (*spec.episodes == 0) throw ConfigError(name_of(spec.names, "episodes"), "0", "must be at least 1");
    learner["max_evaluations"] = *spec.episodes;
  }
  experiment["learner"] = learner;
  if (!spec.styles.empty()) {
    parse_snake_styles(spec.styles, name_of(spec.names, "styles"));
    experiment["styles"] = spec.styles;
  }
  apply_reward_mode(spec.reward_mode, name_of(spec.names, "reward_mode"), experiment);
  if (spec.threads < 1 || spec.threads > 1024)
    throw ConfigError(name_of(spec.names, "threads"), std::to_string(spec.threads), "must be in [1, 1024]");
  return SnakeExperiment::from_json(experiment);
}

SnakeStudyResult snake_study(const SnakeStudySpec& spec, const SnakeStudyCallbacks& callbacks, Evaluator* given) {
  SnakeStudyResult result;
  result.experiment = plan_snake_study(spec);
  const SnakeExperiment& experiment = result.experiment;
  std::optional<OpenMpEvaluator> own;
  Evaluator& evaluator = given ? *given : own.emplace(spec.threads);
  const SnakeLocomotion objective(experiment.locomotion);
  const std::uint64_t budget = experiment.learner.max_evaluations;
  SnakeTrainingOptions options;
  options.callback = [&](std::size_t, std::size_t task, const GenerationRecord& r, const Optimizer&) {
    if (!callbacks.progress) return true;
    std::string line = "snake " + objective.task_name(task) + ": " + std::to_string(r.evaluations);
    if (budget) line += "/" + std::to_string(budget);
    callbacks.progress(line + " episodes, best reward " + short_number(-r.best_fitness));
    return true;
  };
  if (spec.resume) options.resume = &*spec.resume;
  options.save_every = callbacks.save_every;
  options.save = callbacks.save;
  const auto start = std::chrono::steady_clock::now();
  result.training = train_snake(experiment, evaluator, spec.seed, options);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (callbacks.line)
    callbacks.line("snake: " + std::to_string(result.training.styles.size()) + " styles trained in " +
                   fixed_number(result.seconds, 1) + " s");
  result.objective = objective.describe();
  result.evaluator = evaluator.describe();
  result.seed = spec.seed;
  result.threads = spec.threads;
  result.out = spec.out;
  if (!spec.replays) return result;
  // Each style's kept episode again, with the segment poses the page draws (the same bits: run_snake_style).
  result.page_title = "training, seed " + std::to_string(spec.seed);
  for (const SnakeStyleResult& s : result.training.styles)
    result.replays.push_back({to_string(s.style) + " (reward " + short_number(s.episode.reward) + ")",
                              run_snake_style(objective, result.training.controller, s.style,
                                              experiment.locomotion.episode.control_steps, true)});
  return result;
}

namespace {

template <typename T>
nlohmann::json optional_json(const std::optional<T>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json();
}

template <typename T>
std::optional<T> optional_from(const nlohmann::json& value) {
  return value.is_null() ? std::nullopt : std::optional<T>(value.get<T>());
}

}  // namespace

nlohmann::json snake_seed_unit(const SnakeStudySpec& spec) {
  return {{"kind", "snake-seed"},
          {"experiment", spec.experiment},
          {"optimizer", optional_json(spec.optimizer)},
          {"optimizer_parameters", optional_json(spec.optimizer_parameters)},
          {"episodes", optional_json(spec.episodes)},
          {"styles", spec.styles},
          {"reward_mode", optional_json(spec.reward_mode)},
          {"seed", spec.seed},
          {"threads", spec.threads},
          {"out", spec.out},
          {"resume", spec.resume ? spec.resume->to_json() : nlohmann::json()}};
}

nlohmann::json run_snake_seed_unit(const nlohmann::json& unit) {
  SnakeStudySpec spec;
  spec.experiment = unit.at("experiment");
  spec.optimizer = optional_from<std::string>(unit.at("optimizer"));
  spec.optimizer_parameters = optional_from<nlohmann::json>(unit.at("optimizer_parameters"));
  spec.episodes = optional_from<std::uint64_t>(unit.at("episodes"));
  spec.styles = unit.at("styles").get<std::vector<std::string>>();
  spec.reward_mode = optional_from<std::string>(unit.at("reward_mode"));
  spec.seed = unit.at("seed").get<std::uint64_t>();
  spec.threads = unit.at("threads").get<int>();
  spec.out = unit.at("out").get<std::string>();
  if (!unit.at("resume").is_null()) spec.resume = SnakeTrainingState::from_json(unit.at("resume"));
  // The state after the last style holds everything the result is made of; rank 0 replays the episodes.
  std::optional<SnakeTrainingState> last;
  SnakeStudyCallbacks callbacks;
  callbacks.save = [&](const SnakeTrainingState& state) { last = state; };
  const SnakeStudyResult result = snake_study(spec, callbacks);
  if (!last) last = spec.resume;
  if (!last) throw StateError("snake seed " + std::to_string(spec.seed) + ": the training ended before any style");
  return {{"state", last->to_json()}, {"seconds", result.seconds}};
}

SnakeStudyResult snake_study_from_unit(SnakeStudySpec spec, const nlohmann::json& unit_result) {
  spec.resume = SnakeTrainingState::from_json(unit_result.at("state"));
  SnakeStudyResult result = snake_study(spec);
  result.seconds = unit_result.at("seconds").get<double>();
  return result;
}

nlohmann::json SnakeStudyResult::to_json() const {
  nlohmann::json report = {{"command", "snake"},
                           {"experiment", experiment.to_json()},
                           {"objective", objective},
                           {"settings", {{"seed", seed}, {"threads", threads}, {"evaluator", evaluator}, {"out", out}}},
                           {"controller_file", "controller.json"},
                           {"seconds", seconds}};
  report.update(training.to_json());
  return report;
}

std::string SnakeStudyResult::table() const {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof line, "%-9s %9s %7s %7s %13s %9s  %s\n", "style", "reward", "d (m)", "s (m)",
                "heading (deg)", "episodes", "gating row (w_k1 .. w_kk)");
  out << line;
  for (const auto& s : training.styles) {
    std::string row;
    for (Eigen::Index i = 0; i < s.training.gating_weights.size(); ++i) {
      if (i) row += ' ';
      row += fixed_number(s.training.gating_weights[i], 3);
    }
    std::snprintf(line, sizeof line, "%-9s %9s %7s %7s %13s %9llu  %s%s\n", to_string(s.style).c_str(),
                  fixed_number(s.episode.reward, 2).c_str(), fixed_number(s.episode.distance, 2).c_str(),
                  fixed_number(s.episode.side, 2).c_str(), fixed_number(s.episode.heading_degrees, 1).c_str(),
                  static_cast<unsigned long long>(s.training.evaluations), row.c_str(),
                  s.episode.turn_reached ? "  (turn limit reached)" : "");
    out << line;
  }
  return out.str();
}

nlohmann::json SnakeStudyResult::controller_json() const {
  return snake_controller_json(training.controller, experiment.locomotion);
}

void write_snake_files(const std::string& dir, const SnakeStudyResult& result) {
  nlohmann::json report = result.to_json();
  report["build"] = build_info();
  write_output(dir, "snake.json", report.dump(1) + "\n");
  write_output(dir, "controller.json", result.controller_json().dump(1) + "\n");
  write_snake_figures(dir, result.training);
  write_output(dir, "summary.txt", result.table());
}

void write_snake_page(const std::string& path, const std::string& field, const SnakeStudyResult& result) {
  write_snake_html(path, field, result.page_title, result.replays, result.training.controller,
                   result.experiment.locomotion.snake);
}

SnakePlayResult play_snake(const SnakePlaySpec& spec) {
  const SnakeFieldNames& n = spec.names;
  const int modes = (spec.style ? 1 : 0) + (spec.schedule ? 1 : 0) + (spec.goal ? 1 : 0);
  if (modes == 0)
    throw ConfigError(name_of(n, "style"), "missing",
                      name_of(n, "play") + " needs the style to replay (straight, left or right), or " +
                          name_of(n, "schedule") + " or " + name_of(n, "goto"));
  if (modes > 1)
    throw ConfigError(name_of(n, "play"),
                      name_of(n, "style") + ", " + name_of(n, "schedule") + " and " + name_of(n, "goto") + " together",
                      "needs exactly one of " + name_of(n, "style") + " S, " + name_of(n, "schedule") +
                          " STYLE:SECONDS,... or " + name_of(n, "goto") + " X,Y");
  if (spec.blend && spec.style)
    throw ConfigError(name_of(n, "blend"), value_text(*spec.blend),
                      "is for " + name_of(n, "schedule") + " and " + name_of(n, "goto") + " (" + name_of(n, "style") +
                          " holds one row)");
  if (!spec.goal) {
    const std::pair<const char*, std::optional<double>> goal_only[] = {
        {"goal_radius", spec.goal_radius}, {"time_limit", spec.time_limit}, {"turn_on", spec.turn_on},
        {"turn_off", spec.turn_off},       {"max_turn", spec.max_turn},     {"escape_time", spec.escape_time}};
    for (const auto& [field, value] : goal_only)
      if (value) throw ConfigError(name_of(n, field), value_text(*value), "is for " + name_of(n, "goto"));
    if (spec.decide_every)
      throw ConfigError(name_of(n, "decide_every"), std::to_string(*spec.decide_every), "is for " + name_of(n, "goto"));
  }
  if (spec.schedule) return play_schedule(spec);
  if (spec.goal) return play_goal(spec);
  return play_style(spec);
}

void write_snake_play_files(const std::string& dir, const SnakePlayResult& result) {
  nlohmann::json report = result.report;
  report["build"] = build_info();
  write_output(dir, result.stem + ".json", report.dump(1) + "\n");
  if (result.episode)
    write_play_figure(dir, result.figure_title, *result.episode);
  else if (result.run)
    write_steered_figure(dir, result.stem, result.figure_title, *result.run);
}

void write_snake_page(const std::string& path, const std::string& field, const SnakePlayResult& result) {
  write_snake_html(path, field, result.page_title, result.replays, result.controller, result.settings.snake);
}

}  // namespace compctl
