// compctl snake: the paper's second experiment (bench/studies/snake.hpp): flags -> SnakeStudySpec -> snake_study()
// -> files, and `--play CONTROLLER.json` (--style, --schedule or --goto): flags -> SnakePlaySpec -> play_snake().
#include <compctl/core/error.hpp>
#include <compctl/studies/snake.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <compctl/studies/output.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "interruptible.hpp"
#include "progress.hpp"
#include "snake_checkpoint.hpp"

namespace compctl::cli {
namespace {

// Refuses each of keys that settings has; why says what it is for.
void refuse(const Settings& settings, std::initializer_list<const char*> keys, const std::string& why) {
  for (const char* key : keys)
    if (settings.has(key)) throw ConfigError(settings.source(key), settings.values().at(key).dump(), why);
}

std::optional<std::string> text_of(const Settings& settings, const char* key) {
  return settings.has(key) ? std::optional<std::string>(settings.text(key, "")) : std::nullopt;
}

// With --html FILE.html: the browser replay of the run(s).
template <class Result>
void write_page(const Settings& settings, const Result& result) {
  if (!settings.has("html")) return;
  const std::string path = settings.text("html", "");
  write_snake_page(path, settings.source("html"), result);
  std::printf("written %s\n", path.c_str());
}

// --html FILE.html: its folder must take files before the work.
void check_page_folder(const Settings& settings) {
  if (!settings.has("html")) return;
  const std::filesystem::path folder = std::filesystem::path(settings.text("html", "")).parent_path();
  prepare_output_folder(folder.empty() ? "." : folder.string(), settings.source("html"));
}

SnakeStudySpec study_spec(const Settings& settings) {
  SnakeStudySpec spec;
  spec.experiment = settings.object("snake");
  spec.optimizer = text_of(settings, "optimizer");
  if (settings.has("optimizer_params")) spec.optimizer_parameters = settings.object("optimizer_params");
  if (settings.has("episodes")) spec.episodes = settings.integer("episodes", 600, 1, INT64_MAX);
  if (settings.has("styles")) spec.styles = settings.names("styles", "straight,left,right");
  spec.reward_mode = text_of(settings, "reward_mode");
  spec.seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
  spec.threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
  spec.out = settings.text("out", "results/snake");
  spec.replays = settings.has("html");
  spec.names = [&settings](const std::string& key) { return settings.source(key); };
  return spec;
}

void train(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
  refuse(given,
         {"style", "schedule", "blend", "goto", "goal_radius", "time_limit", "turn_on", "turn_off", "decide_every",
          "max_turn", "escape_time"},
         "is for --play; training takes --styles");
  CheckpointSession session = snake_checkpoint_session(checkpoint, given);
  const Settings& settings = session.settings();
  SnakeStudySpec spec = study_spec(settings);
  const SnakeCheckpointing checkpointing(session, plan_snake_study(spec), spec.seed);
  spec.resume = checkpointing.resumed();
  check_page_folder(settings);
  begin_results(spec.out, "snake");

  run_interruptible("snake", spec.out, session, [&] {
    Progress progress(quiet);
    SnakeStudyCallbacks callbacks = checkpointing.callbacks();
    callbacks.progress = [&](const std::string& text) { progress.update(text); };
    callbacks.line = [&](const std::string& text) { progress.line(text); };
    const SnakeStudyResult result = snake_study(spec, callbacks);
    write_snake_files(spec.out, result);
    write_page(settings, result);
    end_results(spec.out, "snake", "complete");
    std::printf("%swall time %.1f s (%d threads)\nwritten %s/snake.json, controller.json, summary.txt and figures\n",
                result.table().c_str(), result.seconds, spec.threads, spec.out.c_str());
    std::printf("%s", checkpointing.summary().c_str());
  });
}

SnakePlaySpec play_spec(const Settings& settings) {
  SnakePlaySpec spec;
  spec.controller = settings.text("play", "");
  spec.snake = settings.object("snake");
  spec.reward_mode = text_of(settings, "reward_mode");
  spec.style = text_of(settings, "style");
  spec.schedule = text_of(settings, "schedule");
  spec.goal = text_of(settings, "goto");
  spec.blend = settings.number("blend");
  spec.goal_radius = settings.number("goal_radius");
  spec.time_limit = settings.number("time_limit");
  spec.turn_on = settings.number("turn_on");
  spec.turn_off = settings.number("turn_off");
  spec.max_turn = settings.number("max_turn");
  spec.escape_time = settings.number("escape_time");
  if (settings.has("decide_every")) spec.decide_every = settings.integer("decide_every", 1, 1, 1000000);
  spec.replays = settings.has("html");
  spec.names = [&settings](const std::string& key) { return settings.source(key); };
  return spec;
}

// --play: replay one style (--style), a schedule (--schedule) or seek a goal (--goto).
void play(const Settings& settings, const CheckpointFlags& checkpoint) {
  reject_checkpoint_flags_for_play(checkpoint);
  refuse(settings, {"optimizer", "optimizer_params", "episodes", "threads", "seed", "styles"},
         "is a training setting; --play replays without training");
  const std::string out = settings.text("out", "results/snake");
  check_page_folder(settings);
  begin_results(out, "snake");
  const SnakePlayResult result = play_snake(play_spec(settings));
  if (!result.stored)
    std::fprintf(stderr, "compctl: notice: %s has no 'snake_locomotion' settings; replayed with the defaults%s\n",
                 result.controller_file.c_str(), settings.has("snake") ? " under --snake" : "");
  write_snake_play_files(out, result);
  std::printf("%swritten %s/%s.json and %s.png\n", result.text.c_str(), out.c_str(), result.stem.c_str(),
              result.stem.c_str());
  write_page(settings, result);
  end_results(out, "snake", "complete");
}

// Training, or with --play a replay.
void run_snake(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
  if (given.has("play")) return play(given, checkpoint);
  train(given, checkpoint, quiet);
}

struct SnakeCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;
};

}  // namespace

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
