// compctl snake: the paper's second experiment (locomotion styles of the planar snake, trained in sequence by
// the incremental learner), with its results file, the trained controller, a table and figures; and
// `--play CONTROLLER.json --style S`, which replays one style of a saved controller without training.
#include <chrono>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/tasks/snake_locomotion.hpp>
#include <compctl/tasks/snake_schedule.hpp>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>

#include <compctl/studies/output.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "snake_checkpoint.hpp"
#include "snake_figures.hpp"
#include "snake_html.hpp"

namespace compctl::cli {
namespace {

std::string fixed(double x, int decimals) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, x);
  return buffer;
}

nlohmann::json episode_json(const SnakeEpisodeResult& e) {
  auto points = [](const std::vector<Vec2>& path) {
    nlohmann::json a = nlohmann::json::array();
    for (const Vec2& p : path) a.push_back({p.x, p.y});
    return a;
  };
  return {{"reward", double_to_json(e.reward)},
          {"distance", double_to_json(e.distance)},
          {"side", double_to_json(e.side)},
          {"forward", double_to_json(e.forward)},
          {"heading_degrees", double_to_json(e.heading_degrees)},
          {"steps", e.steps},
          {"turn_reached", e.turn_reached},
          {"head_trajectory", points(e.head_trajectory)},
          {"centre_of_mass_trajectory", points(e.centre_of_mass_trajectory)}};
}

struct SnakeCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;

  // The results JSON training wrote (snake.json); null for --play.
  nlohmann::json run(const Settings& settings) const {
    if (settings.has("play")) {
      reject_checkpoint_flags_for_play(checkpoint);
      play(settings);
      return nullptr;
    }
    for (const char* play_only : {"style", "schedule", "blend", "goto", "goal_radius", "time_limit", "turn_on",
                                  "turn_off", "decide_every", "max_turn", "escape_time"})
      if (settings.has(play_only))
        throw ConfigError(settings.source(play_only), settings.values().at(play_only).dump(),
                          "is for --play; training takes --styles");
    return train(settings);
  }

  // The reward mode flag, checked against the flag's own name, then written into the episode settings.
  static void apply_reward_mode(const Settings& settings, nlohmann::json& locomotion) {
    if (!settings.has("reward_mode")) return;
    const std::string mode = settings.text("reward_mode", "paper");
    try {
      parse_snake_reward_mode(mode);
    } catch (const ConfigError&) {
      throw ConfigError(settings.source("reward_mode"), "'" + mode + "'", "must be paper or forward");
    }
    if (!locomotion.contains("episode")) locomotion["episode"] = nlohmann::json::object();
    if (!locomotion["episode"].is_object())
      throw ConfigError("episode", locomotion["episode"].dump(), "must be a JSON object");
    locomotion["episode"]["reward_mode"] = mode;
  }

  nlohmann::json train(const Settings& given) const {
    CheckpointSession session = snake_checkpoint_session(checkpoint, given);
    const Settings& settings = session.settings();
    // The experiment: the defaults, then the --snake object, then the flags.
    nlohmann::json experiment_json = settings.object("snake");
    nlohmann::json learner = nlohmann::json::object();
    if (experiment_json.contains("learner")) {
      if (!experiment_json["learner"].is_object())
        throw ConfigError("learner", experiment_json["learner"].dump(), "must be a JSON object");
      learner = experiment_json["learner"];
    }
    if (settings.has("optimizer")) learner["optimizer"] = settings.text("optimizer", "rbm-es");
    if (settings.has("optimizer_params")) learner["optimizer_parameters"] = settings.object("optimizer_params");
    if (settings.has("episodes")) learner["max_evaluations"] = settings.integer("episodes", 600, 1, INT64_MAX);
    experiment_json["learner"] = learner;
    if (settings.has("styles")) {
      const std::vector<std::string> names = settings.names("styles", "straight,left,right");
      parse_snake_styles(names, settings.source("styles"));
      experiment_json["styles"] = names;
    }
    apply_reward_mode(settings, experiment_json);
    const SnakeExperiment experiment = SnakeExperiment::from_json(experiment_json);

    const auto seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
    const auto threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
    const std::string out = settings.text("out", "results/snake");
    const SnakeCheckpointing checkpointing(session, experiment, seed);
    prepare_output_folder(out);

    OpenMpEvaluator evaluator(threads);
    Progress progress(quiet);
    const SnakeLocomotion objective(experiment.locomotion);
    const std::uint64_t budget = experiment.learner.max_evaluations;
    const LearnerCallback callback = [&](std::size_t, std::size_t task, const GenerationRecord& r, const Optimizer&) {
      std::string line = "snake " + objective.task_name(task) + ": " + std::to_string(r.evaluations);
      if (budget) line += "/" + std::to_string(budget);
      line += " episodes, best reward " + short_number(-r.best_fitness);
      progress.update(line);
      return true;
    };
    const auto start = std::chrono::steady_clock::now();
    const SnakeTrainingResult result = train_snake(experiment, evaluator, seed, checkpointing.options(callback));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    progress.line("snake: " + std::to_string(result.styles.size()) + " styles trained in " + fixed(seconds, 1) + " s");

    nlohmann::json report = {
        {"command", "snake"},
        {"build", build_info()},
        {"experiment", experiment.to_json()},
        {"objective", objective.describe()},
        {"settings", {{"seed", seed}, {"threads", threads}, {"evaluator", evaluator.describe()}, {"out", out}}},
        {"controller_file", "controller.json"},
        {"seconds", seconds}};
    report.update(result.to_json());
    write_output(out, "snake.json", report.dump(1) + "\n");
    write_output(out, "controller.json",
                 snake_controller_json(result.controller, experiment.locomotion).dump(1) + "\n");
    write_snake_figures(out, result);
    const std::string table = summary_table(result);
    write_output(out, "summary.txt", table);
    if (settings.has("html")) {
      // Each style's kept episode again, with the segment poses the page draws (the same bits: run_snake_style).
      std::vector<SnakeReplayRun> runs;
      for (const SnakeStyleResult& s : result.styles)
        runs.push_back({to_string(s.style) + " (reward " + short_number(s.episode.reward) + ")",
                        run_snake_style(objective, result.controller, s.style,
                                        experiment.locomotion.episode.control_steps, true)});
      maybe_html(settings, "training, seed " + std::to_string(seed), runs, result.controller,
                 experiment.locomotion.snake);
    }
    std::printf("%swall time %.1f s (%d threads)\nwritten %s/snake.json, controller.json, summary.txt and figures\n",
                table.c_str(), seconds, threads, out.c_str());
    std::printf("%s", checkpointing.summary().c_str());
    return report;
  }

  static std::string summary_table(const SnakeTrainingResult& result) {
    std::ostringstream out;
    char line[512];
    std::snprintf(line, sizeof line, "%-9s %9s %7s %7s %13s %9s  %s\n", "style", "reward", "d (m)", "s (m)",
                  "heading (deg)", "episodes", "gating row (w_k1 .. w_kk)");
    out << line;
    for (const auto& s : result.styles) {
      std::string row;
      for (Eigen::Index i = 0; i < s.training.gating_weights.size(); ++i) {
        if (i) row += ' ';
        row += fixed(s.training.gating_weights[i], 3);
      }
      std::snprintf(line, sizeof line, "%-9s %9s %7s %7s %13s %9llu  %s%s\n", to_string(s.style).c_str(),
                    fixed(s.episode.reward, 2).c_str(), fixed(s.episode.distance, 2).c_str(),
                    fixed(s.episode.side, 2).c_str(), fixed(s.episode.heading_degrees, 1).c_str(),
                    static_cast<unsigned long long>(s.training.evaluations), row.c_str(),
                    s.episode.turn_reached ? "  (turn limit reached)" : "");
      out << line;
    }
    return out.str();
  }

  // A saved controller and the snake it was trained on: the controller file's own settings, laid under
  // --snake and --reward-mode.
  struct Loaded {
    std::string path;
    CompositionalController controller;
    SnakeLocomotion objective;
    bool stored = false;
  };

  static Loaded load(const Settings& settings) {
    const std::string path = settings.text("play", "");
    nlohmann::json file;
    try {
      file = read_json_file(path);
    } catch (const ConfigError& e) {
      throw ConfigError(settings.source("play"), "'" + path + "'", std::string("the controller file: ") + e.what());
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
    } else {
      std::fprintf(stderr, "compctl: notice: %s has no 'snake_locomotion' settings; replaying with the defaults%s\n",
                   path.c_str(), settings.has("snake") ? " under --snake" : "");
    }
    // The stored settings first, so that a bad stored value is blamed on the file, not on a flag.
    try {
      SnakeLocomotionSettings::from_json(locomotion_json);
    } catch (const ConfigError& e) {
      throw StateError(path + ": 'snake_locomotion': " + e.what());
    }
    locomotion_json.merge_patch(settings.object("snake"));
    apply_reward_mode(settings, locomotion_json);
    SnakeLocomotion objective(SnakeLocomotionSettings::from_json(locomotion_json));
    try {
      objective.check_controller(controller);
    } catch (const StateError& e) {
      throw StateError(path + ": " + e.what() + " (not a controller of this snake)");
    }
    return {path, std::move(controller), std::move(objective), stored};
  }

  static std::string row_names(const CompositionalController& controller) {
    std::string rows;
    for (std::size_t k = 0; k < controller.task_count(); ++k)
      rows += (rows.empty() ? "" : ", ") + controller.task_name(k);
    return rows.empty() ? "none" : rows;
  }

  // Every style a steered run may choose must have its row, checked before running (naming the flag).
  static void require_rows(const Settings& settings, const char* flag, const Loaded& loaded,
                           const std::vector<SnakeStyle>& styles) {
    for (SnakeStyle s : styles) {
      bool found = false;
      for (std::size_t k = 0; k < loaded.controller.task_count(); ++k)
        found = found || loaded.controller.task_name(k) == to_string(s);
      if (!found)
        throw ConfigError(settings.source(flag), settings.values().at(flag).dump(),
                          loaded.path + " has no row for style '" + to_string(s) +
                              "' (its rows: " + row_names(loaded.controller) + ")");
    }
  }

  static double blend_of(const Settings& settings) {
    const double blend = settings.number("blend", 0.0);
    if (!(std::isfinite(blend) && blend >= 0.0 && blend <= 60.0))
      throw ConfigError(settings.source("blend"), fixed(blend, 3), "must be between 0 and 60 seconds");
    return blend;
  }

  nlohmann::json play_report(const char* command, const Loaded& loaded) const {
    return {{"command", command},
            {"build", build_info()},
            {"controller_file", loaded.path},
            {"snake_locomotion", loaded.objective.settings().to_json()},
            {"settings_from", loaded.stored ? "the controller file, then --snake and --reward-mode"
                                            : "the defaults, then --snake and --reward-mode"}};
  }

  static void maybe_html(const Settings& settings, const std::string& title, const std::vector<SnakeReplayRun>& runs,
                         const CompositionalController& controller, const SnakeDefinition& snake) {
    if (!settings.has("html")) return;
    const std::string path = settings.text("html", "");
    write_snake_html(path, settings.source("html"), title, runs, controller, snake);
    std::printf("written %s\n", path.c_str());
  }

  static std::string switches_text(const SnakeSteeredRun& run) {
    std::string s = to_string(run.records.front().style) + "@0";
    for (const SnakeSwitch& w : run.switches) s += " " + to_string(w.to) + "@" + fixed(w.time, 2);
    return s;
  }

  // --play: replay one style (--style), a schedule (--schedule) or seek a goal (--goto).
  void play(const Settings& settings) const {
    for (const char* training_only : {"optimizer", "optimizer_params", "episodes", "threads", "seed", "styles"})
      if (settings.has(training_only))
        throw ConfigError(settings.source(training_only), settings.values().at(training_only).dump(),
                          "is a training setting; --play replays without training");
    int modes = 0;
    for (const char* mode : {"style", "schedule", "goto"}) modes += settings.has(mode) ? 1 : 0;
    if (modes == 0)  // named as before --schedule and --goto existed
      throw ConfigError("--style", "missing",
                        "--play needs the style to replay (straight, left or right), or --schedule or --goto");
    if (modes > 1)
      throw ConfigError("--play", "--style, --schedule and --goto together",
                        "needs exactly one of --style S, --schedule STYLE:SECONDS,... or --goto X,Y");
    if (settings.has("blend") && settings.has("style"))
      throw ConfigError(settings.source("blend"), settings.values().at("blend").dump(),
                        "is for --schedule and --goto (--style holds one row)");
    if (!settings.has("goto"))
      for (const char* goal_only :
           {"goal_radius", "time_limit", "turn_on", "turn_off", "decide_every", "max_turn", "escape_time"})
        if (settings.has(goal_only))
          throw ConfigError(settings.source(goal_only), settings.values().at(goal_only).dump(), "is for --goto");
    if (settings.has("schedule")) return play_schedule(settings);
    if (settings.has("goto")) return play_goal(settings);

    const std::string style_name = settings.text("style", "");
    SnakeStyle style = SnakeStyle::straight;
    try {
      style = parse_snake_style(style_name);
    } catch (const ConfigError&) {
      throw ConfigError(settings.source("style"), "'" + style_name + "'", "must be straight, left or right");
    }
    const Loaded loaded = load(settings);
    const std::string& path = loaded.path;
    const CompositionalController& controller = loaded.controller;
    const SnakeLocomotion& objective = loaded.objective;
    std::size_t row = controller.task_count();
    for (std::size_t k = 0; k < controller.task_count() && row == controller.task_count(); ++k)
      if (controller.task_name(k) == style_name) row = k;
    if (row == controller.task_count())
      throw ConfigError(settings.source("style"), "'" + style_name + "'",
                        path + " has no row for this style (its rows: " + row_names(controller) + ")");
    SnakeEpisodeResult episode;
    try {
      episode = objective.episode(controller, row, style);
    } catch (const std::invalid_argument& e) {
      throw StateError(path + ": 'tasks[" + std::to_string(row) + "]': " + e.what());
    }

    const std::string out = settings.text("out", "results/snake");
    prepare_output_folder(out);
    nlohmann::json report = play_report("snake --play", loaded);
    report["style"] = style_name;
    report["row"] = row;
    report["gating_weights"] = vector_to_json(controller.gating_weights(row));
    report["episode"] = episode_json(episode);
    write_output(out, "play.json", report.dump(1) + "\n");
    write_play_figure(out, style_name + " replayed from " + path + " (reward " + short_number(episode.reward) + ")",
                      episode);
    std::printf("%-9s %9s %7s %7s %13s %6s\n%-9s %9s %7s %7s %13s %6d%s\nwritten %s/play.json and play.png\n", "style",
                "reward", "d (m)", "s (m)", "heading (deg)", "steps", style_name.c_str(),
                fixed(episode.reward, 2).c_str(), fixed(episode.distance, 2).c_str(), fixed(episode.side, 2).c_str(),
                fixed(episode.heading_degrees, 1).c_str(), episode.steps,
                episode.turn_reached ? "  (turn limit reached)" : "", out.c_str());
    if (settings.has("html")) {
      // The same episode again, with the segment poses the page draws (the same bits: run_snake_style).
      SnakeSteeredRun run =
          run_snake_style(objective, controller, style, objective.settings().episode.control_steps, true);
      maybe_html(settings, style_name + " replayed from " + path, {{style_name, std::move(run)}}, controller,
                 objective.settings().snake);
    }
  }

  void play_schedule(const Settings& settings) const {
    const std::vector<SnakeScheduleEntry> schedule =
        parse_snake_schedule(settings.text("schedule", ""), settings.source("schedule"));
    const double blend = blend_of(settings);
    const Loaded loaded = load(settings);
    std::vector<SnakeStyle> styles;
    for (const SnakeScheduleEntry& e : schedule) styles.push_back(e.style);
    require_rows(settings, "schedule", loaded, styles);
    const SnakeSteeredRun run = run_snake_schedule(loaded.objective, loaded.controller, schedule, blend);

    const std::string out = settings.text("out", "results/snake");
    prepare_output_folder(out);
    nlohmann::json report = play_report("snake --play --schedule", loaded);
    nlohmann::json entries = nlohmann::json::array();
    for (const SnakeScheduleEntry& e : schedule)
      entries.push_back({{"style", to_string(e.style)}, {"duration", double_to_json(e.duration)}});
    report["schedule"] = entries;
    report["blend"] = double_to_json(blend);
    report["blend_rule"] =
        "linear in the gating weights over round(blend / control_step) control steps, from the row in use; the "
        "mixed table, linear in the weights, moves the same way";
    report["run"] = to_json(run, loaded.controller);
    write_output(out, "schedule.json", report.dump(1) + "\n");
    const SnakeSteeringRecord& end = run.records.back();
    write_steered_figure(out, "schedule",
                         "schedule " + settings.text("schedule", "") + " (blend " + short_number(blend) + " s)", run);
    std::printf(
        "schedule %s, blend %s s: %d control steps (%s s)\nswitches: %s\nend: head (%s, %s) m, centre of mass (%s, "
        "%s) m, heading %s deg\nwritten %s/schedule.json and schedule.png\n",
        settings.text("schedule", "").c_str(), short_number(blend).c_str(), run.steps, fixed(end.time, 2).c_str(),
        switches_text(run).c_str(), fixed(end.head.x, 2).c_str(), fixed(end.head.y, 2).c_str(),
        fixed(end.centre_of_mass.x, 2).c_str(), fixed(end.centre_of_mass.y, 2).c_str(),
        fixed(end.heading * 180.0 / 3.14159265358979323846, 1).c_str(), out.c_str());
    maybe_html(settings, "schedule " + settings.text("schedule", ""), {{"schedule", run}}, loaded.controller,
               loaded.objective.settings().snake);
  }

  void play_goal(const Settings& settings) const {
    const std::vector<std::string> xy = settings.list("goto", "");
    SnakeGoal goal;
    auto coordinate = [&](const std::string& s) {
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
        throw ConfigError(settings.source("goto"), "'" + settings.text("goto", "") + "'",
                          "must be X,Y in metres (the snake's initial frame: x forward, y left)");
      return v;
    };
    if (xy.size() != 2)
      throw ConfigError(settings.source("goto"), "'" + settings.text("goto", "") + "'",
                        "must be X,Y in metres (the snake's initial frame: x forward, y left)");
    goal.position = {coordinate(xy[0]), coordinate(xy[1])};
    constexpr double kDegree = 3.14159265358979323846 / 180.0;
    goal.radius = settings.number("goal_radius", goal.radius);
    goal.time_limit = settings.number("time_limit", goal.time_limit);
    goal.rule.turn_on = settings.number("turn_on", goal.rule.turn_on / kDegree) * kDegree;
    goal.rule.turn_off = settings.number("turn_off", goal.rule.turn_off / kDegree) * kDegree;
    goal.rule.decision_steps = static_cast<int>(settings.integer("decide_every", 1, 1, 1000000));
    goal.rule.max_turn = settings.number("max_turn", goal.rule.max_turn / kDegree) * kDegree;
    const double escape = settings.number("escape_time", 8.0);
    if (!(std::isfinite(escape) && escape > 0.0 && escape <= 3600.0))
      throw ConfigError(settings.source("escape_time"), fixed(escape, 3), "must be in (0, 3600] seconds");
    try {
      goal.validate();
    } catch (const ConfigError& e) {
      const std::string field = e.field();
      std::string flag = "--goto";
      if (field == "goal.radius") flag = settings.source("goal_radius");
      if (field == "goal.time_limit") flag = settings.source("time_limit");
      if (field == "goal.turn_on") flag = settings.source("turn_on");
      if (field == "goal.turn_off") flag = settings.source("turn_off");
      if (field == "goal.max_turn") flag = settings.source("max_turn");
      throw ConfigError(flag, e.value(), std::string(e.what()) + " (--turn-on and --turn-off are in degrees)");
    }
    const double blend = blend_of(settings);
    const Loaded loaded = load(settings);
    require_rows(settings, "goto", loaded, {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right});
    goal.rule.escape_steps =
        std::max(1, static_cast<int>(std::lround(escape / loaded.objective.settings().snake.control_step)));
    const SnakeSteeredRun run = run_snake_goal(loaded.objective, loaded.controller, goal, blend);

    const std::string out = settings.text("out", "results/snake");
    prepare_output_folder(out);
    nlohmann::json report = play_report("snake --play --goto", loaded);
    report["blend"] = double_to_json(blend);
    report["rule"] =
        "bearing b = angle(goal - head) - angle(head - centre of mass), wrapped to (-pi, pi]; every decision_steps "
        "control steps: b > turn_on -> left, b < -turn_on -> right, |b| < turn_off -> straight, else keep; after "
        "turning more than max_turn in one turn, straight for escape_steps (a goal inside the turning circle)";
    report["run"] = to_json(run, loaded.controller);
    write_output(out, "goal.json", report.dump(1) + "\n");
    const SnakeSteeringRecord& end = run.records.back();
    const std::string where = "(" + short_number(goal.position.x) + ", " + short_number(goal.position.y) + ")";
    write_steered_figure(out, "goal",
                         "goal " + where +
                             (run.arrived ? ": arrived at " + fixed(run.arrival_time, 2) + " s"
                                          : ": not reached in " + fixed(end.time, 2) + " s"),
                         run);
    std::printf(
        "goal %s m, radius %s m: %s\nswitches: %s\nend: head (%s, %s) m, %s m from the goal, heading %s deg\n"
        "written %s/goal.json and goal.png\n",
        where.c_str(), short_number(goal.radius).c_str(),
        (run.arrived ? "arrived at " + fixed(run.arrival_time, 2) + " s"
                     : "not reached in " + fixed(end.time, 2) + " s")
            .c_str(),
        switches_text(run).c_str(), fixed(end.head.x, 2).c_str(), fixed(end.head.y, 2).c_str(),
        fixed(run.final_goal_distance, 2).c_str(), fixed(end.heading * 180.0 / 3.14159265358979323846, 1).c_str(),
        out.c_str());
    maybe_html(settings, "goal " + where, {{"goal " + where, run}}, loaded.controller,
               loaded.objective.settings().snake);
  }
};

}  // namespace

nlohmann::json run_snake(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
  SnakeCommand command;
  command.checkpoint = checkpoint;
  command.quiet = quiet;
  return command.run(given);
}

void add_snake_command(CLI::App& app) {
  auto state = std::make_shared<SnakeCommand>();
  CLI::App* command = app.add_subcommand(
      "snake",
      "the paper's experiment 2: snake locomotion styles learnt in sequence; writes DIR/snake.json, controller.json, "
      "figures; --play replays a saved controller");
  Flags& f = state->flags;
  f.add(*command, "optimizer", FlagType::text, "optimiser for every style (default rbm-es)");
  f.add(*command, "optimizer-params", FlagType::json, "the optimiser's parameters as a JSON object");
  f.add(*command, "episodes", FlagType::integer, "episodes (evaluations) per style (default 600, the paper's)");
  f.add(*command, "threads", FlagType::integer, "episodes of a generation run on this many threads (default 2)");
  f.add(*command, "seed", FlagType::integer, "training seed (default 1); style j uses task_seed(seed, j)");
  f.add(*command, "styles", FlagType::text, "styles in training order (default straight,left,right)");
  f.add(*command, "reward-mode", FlagType::text,
        "paper (R_dist log(d + 1) + beta R_side s) or forward (d -> max(f, 0))");
  f.add(*command, "snake", FlagType::json,
        "every setting as a JSON object: snake, cpg, episode, table, styles, tau, learner (e.g. "
        "'{\"episode\": {\"control_steps\": 60}}')");
  f.add(*command, "out", FlagType::text, "results folder (default results/snake)");
  f.add(*command, "play", FlagType::text,
        "CONTROLLER.json: replay one style of a saved controller instead of training");
  f.add(*command, "style", FlagType::text, "with --play: the style (row) to replay");
  f.add(*command, "schedule", FlagType::text,
        "with --play: STYLE:SECONDS,... one continuous episode switching rows at those times (e.g. "
        "straight:2,left:3,right:3); writes DIR/schedule.json and schedule.png");
  f.add(*command, "blend", FlagType::number,
        "with --schedule or --goto: seconds over which the gating row moves linearly to the next style's (default 0)");
  f.add(*command, "goto", FlagType::text,
        "with --play: X,Y (m, initial frame: x forward, y left): steer towards it by the bearing rule; writes "
        "DIR/goal.json and goal.png");
  f.add(*command, "goal-radius", FlagType::number, "with --goto: arrived when the head is this close (m, default 0.3)");
  f.add(*command, "time-limit", FlagType::number, "with --goto: give up after this many seconds (default 60)");
  f.add(*command, "turn-on", FlagType::number, "with --goto: turn when |bearing| exceeds this (degrees, default 20)");
  f.add(*command, "turn-off", FlagType::number,
        "with --goto: back to straight when |bearing| is below this (degrees, default 5)");
  f.add(*command, "decide-every", FlagType::integer,
        "with --goto: apply the rule every this many control steps (default 1)");
  f.add(*command, "max-turn", FlagType::number,
        "with --goto: after turning this much in one turn without facing the goal, go straight to escape (degrees, "
        "default 210, 0: never)");
  f.add(*command, "escape-time", FlagType::number, "with --goto: seconds straight when escaping (default 8)");
  f.add(*command, "html", FlagType::text, "FILE.html: also write a self-contained browser replay of the run(s)");
  add_config_flag(*command, f);
  add_checkpoint_flags(*command, state->checkpoint, kSnakeCheckpointEvery, "generations of the style under way");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { run_snake(state->flags.settings(), state->checkpoint, state->quiet); });
}

}  // namespace compctl::cli
