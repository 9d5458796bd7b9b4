// compctl fit: the paper's first experiment (incremental learning of periodic functions): flags -> FitSpec ->
// fit_study() -> fit.json, CSV, summary table and figures (bench/studies/fit.hpp).
#include <compctl/studies/fit.hpp>
#include <cstdint>
#include <cstdio>
#include <memory>

#include <compctl/studies/output.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "interruptible.hpp"
#include "problem.hpp"
#include "progress.hpp"

namespace compctl::cli {
namespace {

// The experiment: the paper's settings, then the "fitting" object, then the flags.
FitSpec fit_spec(const Settings& settings) {
  nlohmann::json experiment = with_reading(settings.object("fitting"), settings.text("reading"),
                                           settings.has("reading") ? settings.source("reading") : "reading");
  nlohmann::json learner = experiment.value("learner", nlohmann::json::object());
  learner["optimizer"] = settings.text("optimizer", learner.value("optimizer", std::string("rbm-es")));
  if (settings.has("optimizer_params")) learner["optimizer_parameters"] = settings.object("optimizer_params");
  if (settings.has("threshold")) learner["threshold"] = settings.number("threshold", 0.9);
  if (settings.has("max_epochs")) learner["max_epochs"] = settings.integer("max_epochs", 20000, 1, INT64_MAX);
  experiment["learner"] = learner;
  FitSpec spec;
  spec.experiment = FittingExperiment::from_json(experiment);
  spec.trials = static_cast<int>(settings.integer("trials", 25, 1, 100000));
  spec.first_seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
  spec.threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
  spec.baselines = static_cast<int>(settings.integer("baselines", 0, 0, spec.trials));
  spec.scenarios = settings.names("scenarios", "scratch,pretrained");
  check_fit_spec(spec);
  return spec;
}

// "resumed with N finished tasks and M epochs of tasks under way", over all trials of the resume.
void print_resumed(const FitTrialStates& resume) {
  std::size_t tasks = 0;
  std::uint64_t epochs = 0;
  for (const auto& [scenario, states] : resume)
    for (const auto& s : states)
      if (s) {
        tasks += s->done.tasks.size();
        if (s->current) epochs += s->current->run.generations;
      }
  std::printf("resumed with %zu finished tasks and %llu epochs of tasks under way\n", tasks,
              static_cast<unsigned long long>(epochs));
}

void run_fit(const Settings& given, const CheckpointFlags& checkpoint, bool quiet) {
  // Trials give the same bits on any thread count, so the threads may change on resume.
  CheckpointSession session(checkpoint, "fit", given, {"out", "threads", "evaluator"});
  const Settings& settings = session.settings();
  FitSpec spec = fit_spec(settings);
  // With mpi, each trial is a unit a rank runs whole; the checkpoint then records finished trials only.
  const std::unique_ptr<UnitExecutor> units = resolve_unit_executor(settings);
  const std::string out = settings.text("out", "results/fit");
  session.begin(spec.identity());
  if (session.resuming())
    session.checkpoint().restore([&](const nlohmann::json& state) { spec.resume = read_fit_checkpoint(spec, state); });
  begin_results(out, "fit");

  // The latest state, also without a checkpoint: an interruption writes its finished trials to partial.json.
  std::string state;
  const auto write_partial = [&] {
    write_output(
        out, kPartialFile,
        nlohmann::json{{"command", "fit"},
                       {"status", "interrupted"},
                       {"finished_trials", state.empty() ? nlohmann::json::array() : fit_finished_trials(spec, state)}}
                .dump(1) +
            "\n");
  };
  run_interruptible("fit", out, session, write_partial, [&] {
    Progress progress(quiet);
    FitCallbacks callbacks;
    callbacks.progress = [&](const std::string& text) { progress.update(text); };
    callbacks.line = [&](const std::string& text) { progress.line(text); };
    if (session.active()) spec.save_every = session.checkpoint().every();
    callbacks.checkpoint = [&](const std::string& saved) {
      state = saved;
      if (session.active()) session.write_text(saved);
    };
    const FitResult result = fit_study(spec, callbacks, units.get());

    write_fit_files(out, result);
    end_results(out, "fit", "complete");
    std::printf("%s\nwritten %s/fit.json, fit.csv, summary.txt and figures\n", result.summary_table().c_str(),
                out.c_str());
    if (session.active()) std::printf("checkpoint %s\n", session.describe().c_str());
    if (session.resuming()) print_resumed(spec.resume);
  });
}

struct FitCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;
};

}  // namespace

void add_fit_command(CLI::App& app) {
  auto state = std::make_shared<FitCommand>();
  CLI::App* command = app.add_subcommand(
      "fit", "the paper's experiment 1: incremental learning of periodic functions; writes DIR/fit.json, CSV, figures");
  Flags& f = state->flags;
  f.add(*command, "trials", FlagType::integer, "trials per scenario, seeds seed .. seed + trials - 1 (default 25)");
  f.add(*command, "seed", FlagType::integer, "first trial seed (default 1)");
  f.add(*command, "optimizer", FlagType::text, "optimiser for every task (default rbm-es)");
  f.add(*command, "optimizer-params", FlagType::json, "the optimiser's parameters as a JSON object");
  f.add(*command, "threshold", FlagType::number, "error threshold that ends a task (default 0.9, the paper's)");
  f.add(*command, "max-epochs", FlagType::integer, "epoch (generation) limit per task (default 20000, the paper's)");
  f.add(*command, "threads", FlagType::integer, "trials run in parallel on this many threads (default 2)");
  f.add(*command, "evaluator", FlagType::text,
        "openmp (the default) or mpi (under mpiexec): each trial a unit one rank runs whole");
  f.add(*command, "scenarios", FlagType::text, "scratch,pretrained (default both)");
  f.add(*command, "baselines", FlagType::integer,
        "train the monolithic baselines for the first N seeds and write the forgetting table (default 0)");
  f.add(*command, "reading", FlagType::text,
        "experiment 1's sampling: strict (100 samples, two periods), coarse (20, two periods; the default) or "
        "control-rate (20, one period); other samples via --fitting");
  f.add(*command, "fitting", FlagType::json,
        "every experiment setting as a JSON object (network, samples, tau, learner, basis, targets)");
  f.add(*command, "out", FlagType::text, "results folder (default results/fit)");
  add_config_flag(*command, f);
  add_checkpoint_flags(*command, state->checkpoint, 1000, "epochs of each trial's task under way");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { run_fit(state->flags.settings(), state->checkpoint, state->quiet); });
}

}  // namespace compctl::cli
