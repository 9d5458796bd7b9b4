#include "snake_play.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/studies/output.hpp>
#include <filesystem>

#include "snake_checkpoint.hpp"

namespace compctl::cli {
namespace {

SnakePlaySpec play_spec(const Settings& settings) {
  SnakePlaySpec spec;
  spec.controller = settings.text("play", "");
  spec.snake = settings.object("snake");
  spec.reward_mode = settings.text("reward_mode");
  spec.style = settings.text("style");
  spec.schedule = settings.text("schedule");
  spec.goal = settings.text("goto");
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

}  // namespace

void check_page_folder(const Settings& settings) {
  if (!settings.has("html")) return;
  const std::filesystem::path folder = std::filesystem::path(settings.text("html", "")).parent_path();
  prepare_output_folder(folder.empty() ? "." : folder.string(), settings.source("html"));
}

void add_snake_play_flags(CLI::App& command, Flags& f) {
  f.add(command, "play", FlagType::text, "CONTROLLER.json: replay one style of a saved controller instead of training");
  f.add(command, "style", FlagType::text, "with --play: the style (row) to replay");
  f.add(command, "schedule", FlagType::text,
        "with --play: STYLE:SECONDS,... one continuous episode switching rows at those times (e.g. "
        "straight:2,left:3,right:3); writes DIR/schedule.json and schedule.png");
  f.add(command, "blend", FlagType::number,
        "with --schedule or --goto: seconds over which the gating row moves linearly to the next style's (default 0)");
  f.add(command, "goto", FlagType::text,
        "with --play: X,Y (m, initial frame: x forward, y left): steer towards it by the bearing rule; writes "
        "DIR/goal.json and goal.png");
  f.add(command, "goal-radius", FlagType::number, "with --goto: arrived when the head is this close (m, default 0.3)");
  f.add(command, "time-limit", FlagType::number, "with --goto: give up after this many seconds (default 60)");
  f.add(command, "turn-on", FlagType::number, "with --goto: turn when |bearing| exceeds this (degrees, default 20)");
  f.add(command, "turn-off", FlagType::number,
        "with --goto: back to straight when |bearing| is below this (degrees, default 5)");
  f.add(command, "decide-every", FlagType::integer,
        "with --goto: apply the rule every this many control steps (default 1)");
  f.add(command, "max-turn", FlagType::number,
        "with --goto: after turning this much in one turn without facing the goal, go straight to escape (degrees, "
        "default 210, 0: never)");
  f.add(command, "escape-time", FlagType::number, "with --goto: seconds straight when escaping (default 8)");
}

void play_snake_command(const Settings& settings, const CheckpointFlags& checkpoint) {
  reject_checkpoint_flags_for_play(checkpoint);
  settings.refuse({"optimizer", "optimizer_params", "episodes", "threads", "seed", "styles"},
                  "is a training setting; --play replays without training");
  settings.refuse({"evaluator"},
                  "--play replays one episode in this process, on one thread: there is nothing to spread");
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
  write_snake_page_if_asked(settings, result);
  end_results(out, "snake", "complete");
}

}  // namespace compctl::cli
