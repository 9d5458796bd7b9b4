#include <compctl/core/error.hpp>
#include <compctl/studies/compare.hpp>
#include <cstdio>
#include <memory>

#include <compctl/studies/output.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "compare_checkpoint.hpp"
#include "flags.hpp"
#include "interruptible.hpp"
#include "problem.hpp"
#include "progress.hpp"

namespace compctl::cli {
namespace {

CompareSpec compare_spec(const Settings& settings) {
  CompareSpec spec;
  spec.family = resolve_task_family(settings);
  if (settings.has("max_evals") || settings.has("max_generations") || settings.has("max_seconds"))
    spec.limits = resolve_budget(settings, 0);
  spec.target = settings.number("target");
  spec.trials = static_cast<int>(settings.integer("trials", 11, 1, 100000));
  spec.first_seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
  spec.optimizers = settings.names("optimizers", "cma-es");
  spec.optimizer_parameters = settings.object("optimizer_params");
  return spec;
}

struct CompareCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;

  void run() const {
    Settings given = flags.settings();
    CheckpointSession session(checkpoint, "compare", given, {"out", "threads", "evaluator"});
    const Settings& settings = session.settings();
    CompareSpec spec = compare_spec(settings);
    // With mpi, each trial seed is a unit of work that a rank runs whole (its basis trained there), so no
    // population is evaluated here: the evaluator stays serial and unused.
    const std::unique_ptr<UnitExecutor> units = resolve_unit_executor(settings);
    const std::unique_ptr<Evaluator> evaluator = units ? make_evaluator("serial", 1) : resolve_evaluator(settings);
    const ComparePlan plan = plan_compare(spec);
    const std::string out = settings.text("out", "");
    session.begin(plan.identity());
    CompareCheckpoint state;
    if (session.resuming()) restore_compare(session, plan, spec, state);
    if (!out.empty()) begin_results(out, "compare");

    const auto write_partial = [&] {
      write_output(
          out, kPartialFile,
          nlohmann::json{{"command", "compare"}, {"status", "interrupted"}, {"finished_runs", state.done}}.dump(1) +
              "\n");
    };
    run_interruptible("compare", out, session, write_partial, [&] {
      Progress progress(quiet);
      CompareCallbacks callbacks;
      callbacks.progress = [&](const std::string& text) { progress.update(text); };
      callbacks.line = [&](const std::string& text) { progress.line(text); };
      callbacks.basis = [&](std::uint64_t seed, const nlohmann::json& basis) {
        if (!out.empty()) write_compare_basis(out, seed, basis);
      };
      add_compare_checkpoint_callbacks(session, state, callbacks);
      const CompareResult result = compare(spec, *evaluator, callbacks, units.get());

      const bool figure = !out.empty() && write_compare_files(out, result);
      if (!out.empty()) end_results(out, "compare", "complete");
      std::printf("%s\n%s", result.headline().c_str(), result.table().c_str());
      if (!out.empty())
        std::printf("\nwritten %s/compare.json, compare.csv, trials.csv%s%s\n", out.c_str(),
                    figure ? ", compare.png" : "",
                    result.bases.empty() ? "" : ", basis/ (one controller file per seed)");
      if (session.active()) std::printf("checkpoint %s\n", session.describe().c_str());
      if (session.resuming())
        std::printf("resumed after %zu finished runs, at generation %llu of the run under way\n", spec.finished.size(),
                    static_cast<unsigned long long>(state.resumed_generation));
    });
  }
};

}  // namespace

void add_compare_command(CLI::App& app) {
  auto state = std::make_shared<CompareCommand>();
  CLI::App* command =
      app.add_subcommand("compare",
                         "run several optimisers on the same task and seeds (fit:<NAME>, snake:<style>: on a basis "
                         "trained per seed); writes DIR/compare.json and CSVs");
  add_problem_flags(*command, state->flags);
  state->flags.add(*command, "out", FlagType::text,
                   "results folder (compare.json, CSVs, figure); nothing is written without it");
  state->flags.add(*command, "optimizers", FlagType::text, "comma-separated optimiser names, default cma-es");
  state->flags.add(*command, "optimizer-params", FlagType::json,
                   "parameters per optimiser as a JSON object keyed by name, e.g. '{\"cma-es\":{\"popsize\":20}}'");
  state->flags.add(*command, "trials", FlagType::integer,
                   "trials per optimiser (seeds seed .. seed + trials - 1), default 11");
  add_config_flag(*command, state->flags);
  add_checkpoint_flags(*command, state->checkpoint, 50, "generations of the run under way");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
