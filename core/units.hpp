#pragma once
/// A study's independent units of work (a trial, a seed, a benchmark problem), run where an executor puts them:
/// on this process's threads, or on MPI ranks (MpiUnitExecutor, core/mpi_units.hpp). A unit is a JSON
/// description and its result a JSON value, computed by the same UnitRunner wherever it runs.
#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace compctl {

/// Runs one unit from its description; a pure function of it, so results never depend on where it ran.
using UnitRunner = std::function<nlohmann::json(const nlohmann::json& unit)>;

/// What became of one unit.
struct UnitOutcome {
  nlohmann::json result;     ///< the runner's result when it succeeded
  std::string error;         ///< the runner's exception message; empty: it succeeded
  bool interrupted = false;  ///< it threw Interrupted (a stop request, core/stop.hpp): run it again on resume
};

/// Called as each unit ends, from one thread at a time, in the order they end: k is the unit's index.
using UnitDone = std::function<void(std::size_t k, UnitOutcome& outcome)>;

/// Runs independent units and reports each as it ends.
class UnitExecutor {
 public:
  virtual ~UnitExecutor() = default;
  /// Runs every unit (none begins after a stop request; those not begun get no done call) and returns when
  /// all that began have ended. Throws only for the executor's own failures (a lost MPI rank).
  virtual void run(const std::vector<nlohmann::json>& units, const UnitDone& done) = 0;
  /// How the units are spread, for the results' settings: {"name": "threads", "threads": T} or MPI's.
  virtual nlohmann::json describe() const = 0;
};

/// Units on OpenMP threads of this process, dynamically scheduled (units differ a lot in length).
class ThreadUnitExecutor final : public UnitExecutor {
 public:
  /// threads >= 1.
  ThreadUnitExecutor(UnitRunner runner, int threads);
  void run(const std::vector<nlohmann::json>& units, const UnitDone& done) override;
  nlohmann::json describe() const override;

 private:
  UnitRunner runner_;
  int threads_;
};

/// executor.describe() with "unit_threads": the threads each unit runs on, which the executor does not know: how a
/// study's results record the way its units ran.
nlohmann::json describe_units(const UnitExecutor& executor, int unit_threads);

/// runner(unit) as an outcome: its result, or its exception's message, or interrupted.
UnitOutcome run_unit(const UnitRunner& runner, const nlohmann::json& unit);

}  // namespace compctl
