#include "problem.hpp"

#include <cmath>
#include <cstdlib>

#include <compctl/core/error.hpp>
#include <compctl/tasks/registry.hpp>

#ifdef COMPCTL_HAVE_MPI
#include <compctl/core/mpi_evaluator.hpp>
#include <compctl/core/mpi_units.hpp>
#endif

namespace compctl::cli {
namespace {

#ifdef COMPCTL_HAVE_MPI
// The session main() started under an MPI launcher, with at least one rank besides 0.
MpiSession& mpi_session(const Settings& settings) {
  MpiSession* session = MpiSession::current();
  if (!session)
    throw ConfigError(
        settings.source("evaluator"), "'mpi'",
        "needs an MPI launch: mpiexec -n K compctl ... (or srun), K >= 2; rank 0 leads, the others evaluate");
  if (session->size() < 2)
    throw ConfigError(settings.source("evaluator"), "'mpi'",
                      "needs at least 2 MPI ranks (rank 0 leads, the others evaluate), got " +
                          std::to_string(session->size()) + "; launch with mpiexec -n K, K >= 2");
  return *session;
}

// COMPCTL_MPI_TIMEOUT: seconds a silent rank may hold work before the run ends; 0 (unset): none.
double mpi_timeout() {
  const char* timeout = std::getenv("COMPCTL_MPI_TIMEOUT");
  if (!timeout) return 0.0;
  char* end = nullptr;
  const double seconds = std::strtod(timeout, &end);
  if (end == timeout || *end != '\0' || !(seconds > 0.0) || !std::isfinite(seconds))
    throw ConfigError("COMPCTL_MPI_TIMEOUT", std::string("'") + timeout + "'", "must be a number of seconds > 0");
  return seconds;
}
#endif

#ifndef COMPCTL_HAVE_MPI
[[noreturn]] void no_mpi(const Settings& settings) {
  throw ConfigError(
      settings.source("evaluator"), "'mpi'",
      "this compctl was built without MPI; reconfigure with -DCOMPCTL_WITH_MPI=ON (needs libopenmpi-dev)");
}
#endif

// "mpi": rank 0's end of the workers started in main(). --threads counts threads per worker rank, 1 unless
// given: one rank per core is how MPI jobs are usually laid out.
std::unique_ptr<Evaluator> make_mpi_evaluator(const Settings& settings, int threads) {
#ifdef COMPCTL_HAVE_MPI
  MpiEvaluatorSettings mpi;
  mpi.threads = threads;
  mpi.timeout_seconds = mpi_timeout();
  return std::make_unique<MpiEvaluator>(mpi_session(settings), mpi);
#else
  (void)threads;
  no_mpi(settings);
#endif
}

}  // namespace

std::unique_ptr<Task> resolve_task(const Settings& settings) {
  nlohmann::json task_settings = settings.object("task_settings");
  if (settings.has("dim")) task_settings["dimension"] = settings.integer("dim", 10, 1, 100000);
  return make_task(settings.text("task", "sphere"), task_settings);
}

std::unique_ptr<TaskFamily> resolve_task_family(const Settings& settings) {
  nlohmann::json task_settings = settings.object("task_settings");
  if (settings.has("dim")) task_settings["dimension"] = settings.integer("dim", 10, 1, 100000);
  return make_task_family(settings.text("task", "sphere"), task_settings);
}

int evaluator_threads(const Settings& settings) {
  const bool mpi = settings.text("evaluator", "openmp") == "mpi";
  return static_cast<int>(settings.integer("threads", mpi ? 1 : 2, 1, 1024));
}

std::unique_ptr<Evaluator> resolve_evaluator(const Settings& settings) {
  const std::string name = settings.text("evaluator", "openmp");
  if (name == "mpi") return make_mpi_evaluator(settings, evaluator_threads(settings));
  return make_evaluator(name, evaluator_threads(settings));
}

std::unique_ptr<UnitExecutor> resolve_unit_executor(const Settings& settings) {
  const std::string name = settings.text("evaluator", "openmp");
  if (name == "openmp" || name == "serial") return nullptr;
  if (name != "mpi") throw ConfigError(settings.source("evaluator"), "'" + name + "'", "must be serial, openmp or mpi");
#ifdef COMPCTL_HAVE_MPI
  return std::make_unique<MpiUnitExecutor>(mpi_session(settings), mpi_timeout());
#else
  no_mpi(settings);
#endif
}

Budget resolve_budget(const Settings& settings, std::uint64_t default_evals) {
  Budget budget;
  budget.max_evaluations = static_cast<std::uint64_t>(settings.integer("max_evals", 0, 0, INT64_MAX));
  budget.max_generations = static_cast<std::uint64_t>(settings.integer("max_generations", 0, 0, INT64_MAX));
  budget.target = settings.number("target");
  budget.max_seconds = settings.number("max_seconds", 0.0);
  if (budget.max_seconds < 0.0)
    throw ConfigError(settings.source("max_seconds"), std::to_string(budget.max_seconds), "must be >= 0");
  if (!budget.max_evaluations && !budget.max_generations && budget.max_seconds == 0.0)
    budget.max_evaluations = default_evals;
  return budget;
}

nlohmann::json optimizer_parameters(const Settings& settings, const std::string& optimizer, bool keyed_by_name) {
  const nlohmann::json all = settings.object("optimizer_params");
  if (!keyed_by_name) return all;
  const auto it = all.find(optimizer);
  return it == all.end() ? nlohmann::json::object() : *it;
}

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

}  // namespace

void add_problem_flags(CLI::App& command, Flags& flags) {
  for (const auto& [name, type, help] : kProblemFlags) flags.add(command, name, type, help);
}

}  // namespace compctl::cli
