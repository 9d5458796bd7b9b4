// compctl paper: both experiments of the paper (bench/studies/paper.hpp): flags -> PaperSpec -> paper_study() ->
// files; its checkpoints: bench/paper_checkpoint.hpp.
#include <compctl/core/error.hpp>
#include <compctl/studies/output.hpp>
#include <compctl/studies/paper.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "flags.hpp"
#include "interruptible.hpp"
#include "paper_checkpoint.hpp"
#include "problem.hpp"

namespace compctl::cli {
namespace {

namespace fs = std::filesystem;

// An experiment's settings object with the shared flags laid over its learner: optimiser, parameters, budget.
nlohmann::json experiment_json(const Settings& settings, const std::string& key, const char* budget,
                               const char* budget_flag, std::int64_t paper_budget) {
  nlohmann::json experiment = settings.object(key);
  if (!experiment.contains("learner")) experiment["learner"] = nlohmann::json::object();
  nlohmann::json& learner = experiment["learner"];
  if (!learner.is_object()) throw ConfigError(settings.source(key), learner.dump(), "'learner' must be a JSON object");
  learner["optimizer"] = settings.text("optimizer", "rbm-es");
  if (settings.has("optimizer_params")) learner["optimizer_parameters"] = settings.object("optimizer_params");
  if (settings.has(budget_flag) || !learner.contains(budget))
    learner[budget] = settings.integer(budget_flag, paper_budget, 1, 100000000);
  return experiment;
}

PaperSpec paper_spec(const Settings& settings) {
  PaperSpec spec;
  if (settings.has("full") && !settings.values().at("full").is_boolean())
    throw ConfigError(settings.source("full"), settings.values().at("full").dump(), "must be true or false");
  spec.full = settings.has("full") && settings.values().at("full").get<bool>();
  const std::int64_t trials = settings.has("trials") ? settings.integer("trials", 1, 1, 100000) : 0;
  const auto size = [&](const char* key, std::int64_t full_size, std::int64_t reduced_size, bool by_trials = true) {
    return settings.integer(key, by_trials && trials > 0 ? trials : (spec.full ? full_size : reduced_size), 1, 100000);
  };
  spec.fit_trials = size("fit_trials", kPaperFitTrials, kReducedFitTrials);
  spec.snake_seeds = size("snake_trials", kFullSnakeSeeds, kReducedSnakeSeeds);
  // Not set by --trials: the table runs 12 configurations per trial, and its size is its own choice.
  spec.sensitivity_trials = size("sensitivity_trials", kFullSensitivityTrials, kReducedSensitivityTrials, false);
  spec.first_seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX / 2));
  spec.threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
  spec.out = settings.text("out", "results/paper");
  if (spec.out.empty()) throw ConfigError(settings.source("out"), "''", "must name a folder");
  if (fs::exists(spec.out) && !fs::is_directory(spec.out))
    throw ConfigError(settings.source("out"), "'" + spec.out + "'", "is a file, not a folder");
  spec.fit = FittingExperiment::from_json(
      with_reading(experiment_json(settings, "fitting", "max_epochs", "max_epochs", kPaperMaxEpochs),
                   settings.text("reading"), settings.has("reading") ? settings.source("reading") : "reading"));
  spec.snake =
      SnakeExperiment::from_json(experiment_json(settings, "snake", "max_evaluations", "episodes", kPaperEpisodes));
  spec.names = [&settings](const std::string& key) { return settings.has(key) ? settings.source(key) : ""; };
  check_paper_spec(spec);
  return spec;
}

struct PaperCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;
  bool full = false;

  void run() const {
    Settings given = flags.settings();
    if (full) given.set_flag("full", true);
    // Both experiments give the same bits on any thread count, and the results go where --out says.
    CheckpointSession session(checkpoint, "paper", given, {"out", "threads", "evaluator"});
    PaperSpec spec = paper_spec(session.settings());
    // With mpi, the fit trials, the sensitivity table's trials and the snake seeds are units that ranks run whole.
    const std::unique_ptr<UnitExecutor> units = resolve_unit_executor(session.settings());
    if (session.active()) spec.checkpoint = session.folder();
    PaperCheckpointing checkpointing(session, spec);
    begin_results(spec.out, "paper");

    run_interruptible("paper", spec.out, session, [&] {
      Progress progress(quiet);
      const PaperResult result = paper_study(spec, checkpointing.callbacks(progress), units.get());
      write_paper_files(spec.out, result, this_command_line());
      end_results(spec.out, "paper", "complete");
      std::printf("%s", result.fit.summary_table().c_str());
      for (const auto& run : result.snake)
        if (run.result)
          std::printf("snake seed %llu:\n%s", static_cast<unsigned long long>(run.seed), run.result->table().c_str());
      std::string folders = "fit/";
      for (const auto& beside : result.fit_beside) folders += ", " + beside.folder + "/";
      folders += std::string(", ") + kSnakeFolder + "/";
      if (!result.snake_random.empty()) folders += std::string(", ") + kSnakeRandomSearchFolder + "/";
      std::printf(
          "paper: %.1f s in all (experiment 1 %.1f s, experiment 2 %.1f s)\nwritten %s/report.md, paper.json, "
          "sensitivity.json, %s\n",
          result.fit_seconds + result.snake_seconds, result.fit_seconds, result.snake_seconds, spec.out.c_str(),
          folders.c_str());
      if (session.active()) std::printf("checkpoint %s\n", session.describe().c_str());
    });
  }
};

}  // namespace

void add_paper_command(CLI::App& app) {
  auto state = std::make_shared<PaperCommand>();
  CLI::App* command = app.add_subcommand(
      "paper",
      "both experiments of the paper (fit, then snake over several seeds) into one folder with report.md; "
      "a reduced size by default, --full for the paper's");
  command->add_flag(
      "--full", state->full,
      "the paper's sizes: " + std::to_string(kPaperFitTrials) + " fit trials per scenario, " +
          std::to_string(kFullSnakeSeeds) + " snake seeds (default: " + std::to_string(kReducedFitTrials) + " and " +
          std::to_string(kReducedSnakeSeeds) + "); both sizes train " + std::to_string(kPaperMaxEpochs) +
          " epochs per target and " + std::to_string(kPaperEpisodes) + " episodes per style, as in the paper");
  Flags& f = state->flags;
  f.also_known("full");  // --full, a boolean flag of its own
  f.add(*command, "out", FlagType::text, "results folder (default results/paper)");
  f.add(*command, "seed", FlagType::integer, "first seed (default 1): fit trial i and snake run i use seed + i - 1");
  f.add(*command, "threads", FlagType::integer,
        "threads (default 2): fit trials in parallel, snake episodes of a generation");
  f.add(*command, "evaluator", FlagType::text,
        "openmp (the default) or mpi (under mpiexec): the fit trials (and those beside), the sensitivity table's "
        "trials and the snake seeds spread over the ranks, each a unit one rank runs whole");
  f.add(*command, "trials", FlagType::integer,
        "fit trials per scenario and snake seeds, both (overridden by the two below; not the sensitivity table's)");
  f.add(*command, "fit-trials", FlagType::integer, "fit trials per scenario");
  f.add(*command, "snake-trials", FlagType::integer, "snake training runs (seeds)");
  f.add(*command, "sensitivity-trials", FlagType::integer,
        "trials per cell of the sensitivity table (default " + std::to_string(kReducedSensitivityTrials) + ", --full " +
            std::to_string(kFullSensitivityTrials) + ")");
  f.add(*command, "max-epochs", FlagType::integer, "fit: epoch limit per task");
  f.add(*command, "episodes", FlagType::integer, "snake: episodes per style");
  f.add(*command, "optimizer", FlagType::text, "optimiser of both experiments (default rbm-es, the paper's)");
  f.add(*command, "optimizer-params", FlagType::json, "the optimiser's parameters as a JSON object");
  f.add(*command, "reading", FlagType::text,
        "experiment 1's sampling: strict, coarse (the default) or control-rate, as compctl fit --reading; experiment 1 "
        "also runs under strict, beside it");
  f.add(*command, "fitting", FlagType::json, "experiment 1's settings as a JSON object, as compctl fit --fitting");
  f.add(*command, "snake", FlagType::json, "experiment 2's settings as a JSON object, as compctl snake --snake");
  add_config_flag(*command, f);
  add_checkpoint_flags(*command, state->checkpoint, 1000,
                       "epochs of each fit trial's task under way (DIR/fit is the fit's checkpoint)");
  command->add_flag("--quiet", state->quiet, "no progress lines");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
