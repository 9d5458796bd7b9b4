// compctl snake: the paper's second experiment (locomotion styles of the planar snake, trained in sequence by
// the incremental learner), with its results file, the trained controller, a table and figures; and
// `--play CONTROLLER.json --style S`, which replays one style of a saved controller without training.
#include <chrono>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/tasks/snake_locomotion.hpp>
#include <cstdio>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "flags.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "snake_figures.hpp"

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
  bool quiet = false;

  void run() const {
    const Settings settings = flags.settings();
    settings.reject_unknown({"optimizer", "optimizer_params", "episodes", "threads", "seed", "styles", "reward_mode",
                             "snake", "out", "play", "style"});
    if (settings.has("play")) return play(settings);
    if (settings.has("style"))
      throw ConfigError(settings.source("style"), settings.values().at("style").dump(),
                        "is for --play; training takes --styles");
    train(settings);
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

  void train(const Settings& settings) const {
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
      const std::vector<std::string> names = settings.list("styles", "straight,left,right");
      parse_snake_styles(names, settings.source("styles"));
      experiment_json["styles"] = names;
    }
    apply_reward_mode(settings, experiment_json);
    const SnakeExperiment experiment = SnakeExperiment::from_json(experiment_json);

    const auto seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
    const auto threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
    const std::string out = settings.text("out", "results/snake");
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
    const SnakeTrainingResult result = train_snake(experiment, evaluator, seed, callback);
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
    std::printf("%swall time %.1f s (%d threads)\nwritten %s/snake.json, controller.json, summary.txt and figures\n",
                table.c_str(), seconds, threads, out.c_str());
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

  // --play: the controller file, its own snake settings (laid under --snake and --reward-mode), one episode.
  void play(const Settings& settings) const {
    for (const char* training_only : {"optimizer", "optimizer_params", "episodes", "threads", "seed", "styles"})
      if (settings.has(training_only))
        throw ConfigError(settings.source(training_only), settings.values().at(training_only).dump(),
                          "is a training setting; --play replays without training");
    const std::string path = settings.text("play", "");
    if (!settings.has("style"))
      throw ConfigError("--style", "missing", "--play needs the style to replay (straight, left or right)");
    const std::string style_name = settings.text("style", "");
    SnakeStyle style = SnakeStyle::straight;
    try {
      style = parse_snake_style(style_name);
    } catch (const ConfigError&) {
      throw ConfigError(settings.source("style"), "'" + style_name + "'", "must be straight, left or right");
    }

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
    const SnakeLocomotion objective(SnakeLocomotionSettings::from_json(locomotion_json));
    try {
      objective.check_controller(controller);
    } catch (const StateError& e) {
      throw StateError(path + ": " + e.what() + " (not a controller of this snake)");
    }
    std::size_t row = controller.task_count();
    std::string rows;
    for (std::size_t k = 0; k < controller.task_count(); ++k) {
      if (controller.task_name(k) == style_name && row == controller.task_count()) row = k;
      rows += (rows.empty() ? "" : ", ") + controller.task_name(k);
    }
    if (row == controller.task_count())
      throw ConfigError(settings.source("style"), "'" + style_name + "'",
                        path + " has no row for this style (its rows: " + (rows.empty() ? "none" : rows) + ")");
    SnakeEpisodeResult episode;
    try {
      episode = objective.episode(controller, row, style);
    } catch (const std::invalid_argument& e) {
      throw StateError(path + ": 'tasks[" + std::to_string(row) + "]': " + e.what());
    }

    const std::string out = settings.text("out", "results/snake");
    prepare_output_folder(out);
    nlohmann::json report = {{"command", "snake --play"},
                             {"build", build_info()},
                             {"controller_file", path},
                             {"style", style_name},
                             {"row", row},
                             {"gating_weights", vector_to_json(controller.gating_weights(row))},
                             {"snake_locomotion", objective.settings().to_json()},
                             {"settings_from", stored ? "the controller file, then --snake and --reward-mode"
                                                      : "the defaults, then --snake and --reward-mode"},
                             {"episode", episode_json(episode)}};
    write_output(out, "play.json", report.dump(1) + "\n");
    write_play_figure(out, style_name + " replayed from " + path + " (reward " + short_number(episode.reward) + ")",
                      episode);
    std::printf("%-9s %9s %7s %7s %13s %6s\n%-9s %9s %7s %7s %13s %6d%s\nwritten %s/play.json and play.png\n", "style",
                "reward", "d (m)", "s (m)", "heading (deg)", "steps", style_name.c_str(),
                fixed(episode.reward, 2).c_str(), fixed(episode.distance, 2).c_str(), fixed(episode.side, 2).c_str(),
                fixed(episode.heading_degrees, 1).c_str(), episode.steps,
                episode.turn_reached ? "  (turn limit reached)" : "", out.c_str());
  }
};

}  // namespace

void add_snake_command(CLI::App& app) {
  auto state = std::make_shared<SnakeCommand>();
  CLI::App* command = app.add_subcommand(
      "snake",
      "the paper's experiment 2: snake locomotion styles learnt in sequence; writes DIR/snake.json, controller.json, "
      "figures; --play replays a saved controller");
  Flags& f = state->flags;
  f.add(*command, "optimizer", "optimiser for every style (default rbm-es)");
  f.add(*command, "optimizer-params", "the optimiser's parameters as a JSON object");
  f.add(*command, "episodes", "episodes (evaluations) per style (default 600, the paper's)");
  f.add(*command, "threads", "episodes of a generation run on this many threads (default 2)");
  f.add(*command, "seed", "training seed (default 1); style j uses task_seed(seed, j)");
  f.add(*command, "styles", "styles in training order (default straight,left,right)");
  f.add(*command, "reward-mode", "paper (R_dist log(d + 1) + beta R_side s) or forward (d -> max(f, 0))");
  f.add(*command, "snake",
        "every setting as a JSON object: snake, cpg, episode, table, styles, tau, learner (e.g. "
        "'{\"episode\": {\"control_steps\": 60}}')");
  f.add(*command, "out", "results folder (default results/snake)");
  f.add(*command, "play", "CONTROLLER.json: replay one style of a saved controller instead of training");
  f.add(*command, "style", "with --play: the style (row) to replay");
  add_config_flag(*command, f);
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
