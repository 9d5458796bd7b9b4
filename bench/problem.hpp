#pragma once
/// The parts every optimisation command resolves from its settings: the task, the optimiser, the
/// evaluator and the budget. All validation happens here, before anything is written.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/task.hpp>
#include <compctl/core/units.hpp>
#include <compctl/tasks/task_family.hpp>

#include "flags.hpp"
#include "settings.hpp"

namespace compctl::cli {

/// Builds the task from "task", "dim" and "task_settings". Throws ConfigError.
std::unique_ptr<Task> resolve_task(const Settings& settings);
/// The task family of "task", "dim" and "task_settings" (make_task_family(): "fit:<NAME>" and "snake:<style>" are
/// trained per trial seed, any other task is the same for every seed). Throws ConfigError.
std::unique_ptr<TaskFamily> resolve_task_family(const Settings& settings);
/// The threads of each evaluating process: "threads" (default 2; under "evaluator" mpi, per worker rank, default 1).
int evaluator_threads(const Settings& settings);
/// Builds the evaluator from "evaluator" (default openmp) and evaluator_threads().
std::unique_ptr<Evaluator> resolve_evaluator(const Settings& settings);
/// Where a study's units run, from "evaluator": null for serial and openmp (the study's own threads), the MPI
/// ranks for mpi.
std::unique_ptr<UnitExecutor> resolve_unit_executor(const Settings& settings);
/// The budget from "max_evals", "max_generations", "target", "max_seconds"; default_evals applies when
/// none of them is set.
Budget resolve_budget(const Settings& settings, std::uint64_t default_evals);
/// "optimizer_params" for one optimiser: either the parameters themselves (one optimiser) or an object
/// keyed by optimiser name (several).
nlohmann::json optimizer_parameters(const Settings& settings, const std::string& optimizer, bool keyed_by_name);
/// The flags optimize and compare share: task, dimension, seed, threads, evaluator, budget.
void add_problem_flags(CLI::App& command, Flags& flags);

}  // namespace compctl::cli
