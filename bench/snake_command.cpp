// compctl snake: the paper's second experiment (bench/studies/snake.hpp): flags -> SnakeStudySpec -> snake_study()
// -> files; `--play CONTROLLER.json` is in snake_play.cpp.
#include <compctl/core/error.hpp>
#include <compctl/studies/snake.hpp>
#include <cstdio>
#include <memory>

#include <compctl/studies/output.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "interruptible.hpp"
#include "problem.hpp"
#include "progress.hpp"
#include "snake_checkpoint.hpp"
#include "snake_play.hpp"

namespace compctl::cli {
namespace {

SnakeStudySpec study_spec(const Settings& settings) {
  SnakeStudySpec spec;
  spec.experiment = settings.object("snake");
  spec.optimizer = settings.text("optimizer");
  if (settings.has("optimizer_params")) spec.optimizer_parameters = settings.object("optimizer_params");
  if (settings.has("episodes")) spec.episodes = settings.integer("episodes", 600, 1, INT64_MAX);
  if (settings.has("styles")) spec.styles = settings.names("styles", "straight,left,right");
  spec.reward_mode = settings.text("reward_mode");
  spec.seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
  // What each episode runs on: under mpi, a worker rank's threads (snake.json's settings.threads).
  spec.threads = evaluator_threads(settings);
  spec.out = settings.text("out", "results/snake");
  spec.replays = settings.has("html");
  spec.names = [&settings](const std::string& key) { return settings.source(key); };
  return spec;
}

void train(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
  given.refuse({"style", "schedule", "blend", "goto", "goal_radius", "time_limit", "turn_on", "turn_off",
                "decide_every", "max_turn", "escape_time"},
               "is for --play; training takes --styles");
  CheckpointSession session = snake_checkpoint_session(checkpoint, given);
  const Settings& settings = session.settings();
  SnakeStudySpec spec = study_spec(settings);
  const SnakeCheckpointing checkpointing(session, plan_snake_study(spec), spec.seed);
  spec.resume = checkpointing.resumed();
  // One training (each style starts from the rows before it): with mpi, each generation's episodes go to the ranks.
  const std::unique_ptr<Evaluator> evaluator = resolve_evaluator(settings);
  check_page_folder(settings);
  begin_results(spec.out, "snake");

  run_interruptible("snake", spec.out, session, [&] {
    Progress progress(quiet);
    SnakeStudyCallbacks callbacks = checkpointing.callbacks();
    callbacks.progress = [&](const std::string& text) { progress.update(text); };
    callbacks.line = [&](const std::string& text) { progress.line(text); };
    const SnakeStudyResult result = snake_study(spec, callbacks, evaluator.get());
    write_snake_files(spec.out, result);
    write_snake_page_if_asked(settings, result);
    end_results(spec.out, "snake", "complete");
    const std::string layout = result.evaluator.value("name", "") == "mpi"
                                   ? result.evaluator.at("ranks").dump() + " MPI ranks, " +
                                         std::to_string(spec.threads) + " threads per worker"
                                   : std::to_string(spec.threads) + " threads";
    std::printf("%swall time %.1f s (%s)\nwritten %s/snake.json, controller.json, summary.txt and figures\n",
                result.table().c_str(), result.seconds, layout.c_str(), spec.out.c_str());
    std::printf("%s", checkpointing.summary().c_str());
  });
}

// Training, or with --play a replay.
void run_snake(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
  if (given.has("play")) return play_snake_command(given, checkpoint);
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
  f.add(*command, "threads", FlagType::integer,
        "episodes of a generation run on this many threads (default 2; with mpi: per worker rank, default 1)");
  f.add(*command, "evaluator", FlagType::text,
        "openmp (the default), serial or mpi (under mpiexec: each generation's episodes on ranks 1..K-1)");
  f.add(*command, "seed", FlagType::integer, "training seed (default 1); style j uses task_seed(seed, j)");
  f.add(*command, "styles", FlagType::text, "styles in training order (default straight,left,right)");
  f.add(*command, "reward-mode", FlagType::text,
        "paper (R_dist log(d + 1) + beta R_side s) or forward (d -> max(f, 0))");
  f.add(*command, "snake", FlagType::json,
        "every setting as a JSON object: snake, cpg, episode, table, styles, tau, learner (e.g. "
        "'{\"episode\": {\"control_steps\": 60}}')");
  f.add(*command, "out", FlagType::text, "results folder (default results/snake)");
  add_snake_play_flags(*command, f);
  f.add(*command, "html", FlagType::text, "FILE.html: also write a self-contained browser replay of the run(s)");
  add_config_flag(*command, f);
  add_checkpoint_flags(*command, state->checkpoint, kSnakeCheckpointEvery, "generations of the style under way");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { run_snake(state->flags.settings(), state->checkpoint, state->quiet); });
}

}  // namespace compctl::cli
