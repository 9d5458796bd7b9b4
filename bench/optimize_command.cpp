// compctl optimize: one optimiser on one task (the run loop, core/run.hpp), with checkpoints; writes run.json.
#include <cstdio>
#include <memory>
#include <optional>

#include <compctl/core/json.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>

#include <compctl/studies/output.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "interruptible.hpp"
#include "problem.hpp"
#include "progress.hpp"

namespace compctl::cli {
namespace {

// Everything a run needs, resolved and validated before anything is written.
struct OptimizePlan {
  std::unique_ptr<Task> task;
  std::unique_ptr<Evaluator> evaluator;
  Budget budget;
  std::uint64_t seed = 1;
  std::string name;
  std::unique_ptr<Optimizer> optimizer;
  std::string out;
  nlohmann::json resolved;  // run.json's "settings"
};

OptimizePlan resolve_plan(const Settings& settings) {
  OptimizePlan plan;
  plan.task = resolve_task(settings);
  plan.evaluator = resolve_evaluator(settings);
  plan.budget = resolve_budget(settings, 10000 * static_cast<std::uint64_t>(plan.task->dimension()));
  // Like compare: without a target a run stops at the task's known optimum + 1e-8, where one is known.
  if (!settings.has("target"))
    if (const std::optional<double> optimum = plan.task->known_optimum()) plan.budget.target = *optimum + 1e-8;
  plan.budget.validate();
  plan.seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
  plan.name = settings.text("optimizer", "cma-es");
  plan.optimizer =
      make_optimizer(plan.name, plan.task->search_space(), optimizer_parameters(settings, plan.name, false), plan.seed);
  plan.out = settings.text("out", "results/optimize");
  plan.resolved = {{"task", plan.task->describe()},
                   {"optimizer", plan.name},
                   {"optimizer_parameters", plan.optimizer->parameters()},
                   {"seed", plan.seed},
                   {"evaluator", plan.evaluator->describe()},
                   {"budget", plan.budget.to_json()}};
  return plan;
}

void print_summary(const OptimizePlan& plan, const RunResult& result) {
  std::printf(
      "optimizer    %s\ntask         %s (dimension %lld)\nbest         %.10g\nevaluations  %llu\n"
      "generations  %llu\nstop         %s (%s)\nseconds      %.3f\n",
      plan.name.c_str(), plan.task->name().c_str(), static_cast<long long>(plan.task->dimension()), result.best.fitness,
      static_cast<unsigned long long>(result.evaluations), static_cast<unsigned long long>(result.generations),
      std::string(stop_name(result.stop_reason)).c_str(), std::string(stop_message(result.stop_reason)).c_str(),
      result.seconds);
  std::printf("written      %s/run.json\n", plan.out.c_str());
}

struct OptimizeCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;

  void run() const {
    Settings given = flags.settings();
    // The output folder and the evaluator may change on resume: they do not change the results.
    CheckpointSession session(checkpoint, "optimize", given, {"out", "threads", "evaluator"});
    const OptimizePlan plan = resolve_plan(session.settings());
    nlohmann::json identity = plan.resolved;
    identity.erase("evaluator");
    session.begin(identity);
    RunCheckpoint run_checkpoint(session);
    RunOptions options;
    options.budget = plan.budget;
    const std::optional<RunResult> finished = run_checkpoint.restore(*plan.optimizer, options);
    begin_results(plan.out, "optimize");

    run_interruptible("optimize", plan.out, session, [&] {
      Progress progress(quiet);
      const std::string what = plan.name + " on " + plan.task->name();
      options.state_callbacks.push_back(
          [&](const RunResult& so_far, const Optimizer& o) { run_checkpoint.save(so_far, o, false); });
      options.callbacks.push_back([&](const GenerationRecord& r, const Optimizer&) {
        progress.update(what + ": generation " + std::to_string(r.generation) + ", " + std::to_string(r.evaluations) +
                        " evaluations, best " + short_number(r.best_fitness));
        return true;
      });
      const RunResult result =
          finished ? *finished : compctl::run(*plan.optimizer, *plan.task, *plan.evaluator, options);
      run_checkpoint.save(result, *plan.optimizer, true);
      progress.line(what + ": " + std::string(stop_message(result.stop_reason)));

      nlohmann::json report = {{"command", "optimize"}, {"build", build_info()}, {"settings", plan.resolved}};
      report.update(result.to_json());
      write_output(plan.out, "run.json", report.dump(1) + "\n");
      end_results(plan.out, "optimize", "complete");
      print_summary(plan, result);
      if (session.active()) std::printf("checkpoint   %s\n", session.describe().c_str());
      if (session.resuming())
        std::printf("resumed      from generation %llu\n",
                    static_cast<unsigned long long>(options.resume ? options.resume->generations : result.generations));
    });
  }
};

}  // namespace

void add_optimize_command(CLI::App& app) {
  auto state = std::make_shared<OptimizeCommand>();
  CLI::App* command = app.add_subcommand("optimize", "run one optimiser on one task; writes DIR/run.json");
  add_problem_flags(*command, state->flags);
  state->flags.add(*command, "out", FlagType::text, "results folder (default results/optimize)");
  state->flags.add(*command, "optimizer", FlagType::text, "optimiser name (`compctl list`), default cma-es");
  state->flags.add(*command, "optimizer-params", FlagType::json,
                   "the optimiser's parameters as a JSON object, e.g. '{\"popsize\":20}'");
  add_config_flag(*command, state->flags);
  add_checkpoint_flags(*command, state->checkpoint, 50, "generations");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
