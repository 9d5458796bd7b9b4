#pragma once
/// MpiEvaluator: evaluates a batch over MPI ranks (rank 0 runs the optimiser, the others evaluate), bit-identical
/// to SerialEvaluator for any ranks and threads; only with COMPCTL_WITH_MPI. Design: docs/mpi.md.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "evaluator.hpp"
#include "mpi_session.hpp"
#include "task.hpp"
#include "units.hpp"

namespace compctl {

/// Rebuilds a task on a worker rank from its Task::describe(); the compctl program passes the task
/// registry's task_from_description (core knows no concrete task). Throws what the registry throws.
using TaskBuilder = std::function<std::unique_ptr<Task>(const nlohmann::json& description)>;

/// How an MpiEvaluator spreads its work.
struct MpiEvaluatorSettings {
  int threads = 1;                         ///< OpenMP threads per worker rank (dynamic schedule inside)
  std::size_t candidates_per_message = 0;  ///< 0: chosen from the measured cost of an evaluation
  int workers = 0;                         ///< use ranks 1..workers only; 0: every rank but 0
  /// > 0: a worker that holds candidates and sends nothing for this long ends the run (MpiWorkerLost);
  /// 0: rely on the launcher, which ends the job when a rank dies (mpiexec does; srun with
  /// --kill-on-bad-exit=1).
  double timeout_seconds = 0.0;

  /// Throws ConfigError naming the field (threads < 1, workers < 0 or >= ranks, timeout < 0 or NaN).
  void validate(int ranks) const;
  /// The settings as written into describe() ("candidates_per_message": "auto" for 0).
  nlohmann::json to_json() const;
};

/// Thrown on rank 0 when a worker cannot be reached or stays silent past the timeout. The session is then
/// marked broken, so that it aborts the whole job on exit instead of waiting for the lost rank.
class MpiWorkerLost : public std::runtime_error {
 public:
  /// rank: the lost worker (-1 when the failing call names none); message: what happened, for the user.
  MpiWorkerLost(int rank, const std::string& message) : std::runtime_error(message), rank_(rank) {}
  /// The lost worker's rank, or -1.
  int rank() const { return rank_; }

 private:
  int rank_;
};

/// The evaluator of rank 0 (docs/mpi.md). Holds no MPI state of its own beyond its task's number
/// and measured cost, so several may be used one after the other on the same workers.
class MpiEvaluator final : public Evaluator {
 public:
  /// On rank 0 of session. Throws ConfigError when the session has fewer than 2 ranks or the settings are
  /// invalid, std::logic_error on another rank.
  explicit MpiEvaluator(MpiSession& session, MpiEvaluatorSettings settings = {});

  /// "mpi".
  std::string name() const override { return "mpi"; }
  /// As Evaluator::evaluate, from the main thread only. Also throws ConfigError when a worker cannot
  /// rebuild the task from its description, MpiWorkerLost when a worker is lost, std::logic_error when
  /// called from another thread or after the workers were stopped.
  std::vector<double> evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                               std::uint64_t generation) override;
  /// {"name": "mpi", "ranks", "workers", "threads", "candidates_per_message" ("auto" or a number),
  /// "timeout_seconds"}.
  nlohmann::json describe() const override;

  /// Candidates per message for a batch of n (the automatic choice, or the fixed setting).
  std::size_t candidates_per_message(std::size_t n) const;
  /// The worker ranks in use (1..workers()).
  int workers() const { return workers_; }

 private:
  MpiSession& session_;
  MpiEvaluatorSettings settings_;
  int workers_ = 0;
  std::string description_;              // of the task evaluated last
  std::uint64_t task_serial_ = 0;        // its number in the protocol
  double seconds_per_candidate_ = -1.0;  // measured on the workers for that task; < 0: not yet
};

/// The loop of ranks 1..K-1: receives tasks (rebuilt with build and kept until the description changes)
/// and candidates, returns fitnesses, and runs a study's units with run_unit (MpiUnitExecutor, mpi_units.hpp),
/// until rank 0 calls stop_evaluation_workers. Returns the exit code rank
/// 0 sent with the stop, or 1 after an MPI failure (the session is then marked broken). Throws
/// std::logic_error on rank 0.
int serve_evaluations(MpiSession& session, const TaskBuilder& build, const UnitRunner& run_unit = {});

/// Rank 0: ends every worker's serve_evaluations with exit_code and marks the session finished. Does
/// nothing on a broken session (its destructor aborts the job). Throws std::logic_error on another rank.
void stop_evaluation_workers(MpiSession& session, int exit_code);

}  // namespace compctl
