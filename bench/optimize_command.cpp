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
#include "problem.hpp"
#include "progress.hpp"

namespace compctl::cli {
namespace {

struct ProblemFlag {
  const char* name;
  FlagType type;
  const char* help;
};
constexpr ProblemFlag kProblemFlags[] = {
    {"task", FlagType::text, "task name (`compctl list`), default sphere"},
    {"dim", FlagType::integer, "task dimension (test functions), default 10"},
    {"task-settings", FlagType::json, "task settings as a JSON object, e.g. '{\"init_lower\":-5}'"},
    {"seed", FlagType::integer, "run seed (the optimiser's and the evaluations' streams derive from it), default 1"},
    {"threads", FlagType::integer, "evaluation threads, default 2 (with mpi: threads per worker rank, default 1)"},
    {"evaluator", FlagType::text, "serial, openmp or mpi (under mpiexec), default openmp"},
    {"max-evals", FlagType::integer, "evaluation budget (default 10000 x dimension when no other budget is set)"},
    {"max-generations", FlagType::integer, "generation budget"},
    {"target", FlagType::number,
     "stop once the best fitness (minimised; a snake-table task's is minus its reward) is <= this (default: the "
     "task's known optimum + 1e-8 where one is known, compare --task fit:* 0.9; optimize --target null: none); with "
     "compare --task snake:*, the "
     "final reward a trial must reach to succeed (no stop)"},
    {"max-seconds", FlagType::number, "wall-time budget"},
};

struct OptimizeCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;

  void run() const {
    Settings given = flags.settings();
    // The output folder and the evaluator may change on resume: they do not change the results.
    CheckpointSession session(checkpoint, "optimize", given, {"out", "threads", "evaluator"});
    const Settings& settings = session.settings();
    // Resolve and validate everything before anything is written.
    const std::unique_ptr<Task> task = resolve_task(settings);
    const std::unique_ptr<Evaluator> evaluator = resolve_evaluator(settings);
    Budget budget = resolve_budget(settings, 10000 * static_cast<std::uint64_t>(task->dimension()));
    // Like compare: without a target a run stops at the task's known optimum + 1e-8, where one is known.
    if (!settings.has("target"))
      if (const std::optional<double> optimum = task->known_optimum()) budget.target = *optimum + 1e-8;
    budget.validate();
    const auto seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
    const std::string name = settings.text("optimizer", "cma-es");
    const std::unique_ptr<Optimizer> optimizer =
        make_optimizer(name, task->search_space(), optimizer_parameters(settings, name, false), seed);
    const std::string out = settings.text("out", "results/optimize");
    nlohmann::json resolved = {{"task", task->describe()},
                               {"optimizer", name},
                               {"optimizer_parameters", optimizer->parameters()},
                               {"seed", seed},
                               {"evaluator", evaluator->describe()},
                               {"budget", budget.to_json()}};
    nlohmann::json identity = resolved;
    identity.erase("evaluator");
    session.begin(identity);

    RunOptions options;
    options.budget = budget;
    std::optional<RunResult> finished;
    // The history goes to its own append-only file, so that a write costs the state, not the whole history.
    std::optional<HistoryLog> history;
    if (session.active()) history.emplace(session.folder());
    auto state_of = [&](const RunResult& so_far, const Optimizer& o, bool done) {
      history->append(so_far.history);
      RunResult head = so_far;
      head.history.clear();
      nlohmann::json state = run_state_json(head, o);
      state["history_length"] = so_far.history.size();
      state["finished"] = done;
      return state;
    };
    if (session.resuming())
      session.checkpoint().restore([&](const nlohmann::json& state) {
        RunResult so_far = restore_run_state(state, *optimizer);
        so_far.history = history->restore(state.at("history_length").get<std::size_t>());
        if (state.at("finished").get<bool>())
          finished = std::move(so_far);
        else
          options.resume = std::move(so_far);
      });
    prepare_output_folder(out);

    Progress progress(quiet);
    options.state_callbacks.push_back([&](const RunResult& so_far, const Optimizer& o) {
      if (session.due(so_far.generations)) session.write(state_of(so_far, o, false));
    });
    options.callbacks.push_back([&](const GenerationRecord& r, const Optimizer&) {
      progress.update(name + " on " + task->name() + ": generation " + std::to_string(r.generation) + ", " +
                      std::to_string(r.evaluations) + " evaluations, best " + short_number(r.best_fitness));
      return true;
    });
    const RunResult result = finished ? *finished : compctl::run(*optimizer, *task, *evaluator, options);
    if (session.active()) session.write(state_of(result, *optimizer, true));
    progress.line(name + " on " + task->name() + ": " + std::string(stop_message(result.stop_reason)));

    nlohmann::json report = {{"command", "optimize"}, {"build", build_info()}, {"settings", resolved}};
    report.update(result.to_json());
    write_output(out, "run.json", report.dump(1) + "\n");

    std::printf(
        "optimizer    %s\ntask         %s (dimension %lld)\nbest         %.10g\nevaluations  %llu\n"
        "generations  %llu\nstop         %s (%s)\nseconds      %.3f\n",
        name.c_str(), task->name().c_str(), static_cast<long long>(task->dimension()), result.best.fitness,
        static_cast<unsigned long long>(result.evaluations), static_cast<unsigned long long>(result.generations),
        std::string(stop_name(result.stop_reason)).c_str(), std::string(stop_message(result.stop_reason)).c_str(),
        result.seconds);
    std::printf("written      %s/run.json\n", out.c_str());
    if (session.active()) std::printf("checkpoint   %s\n", session.describe().c_str());
    if (session.resuming())
      std::printf("resumed      from generation %llu\n",
                  static_cast<unsigned long long>(options.resume ? options.resume->generations : result.generations));
  }
};

}  // namespace

void add_problem_flags(CLI::App& command, Flags& flags) {
  for (const auto& [name, type, help] : kProblemFlags) flags.add(command, name, type, help);
}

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
