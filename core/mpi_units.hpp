#pragma once
/// MpiUnitExecutor: a study's independent units (fit trials, snake seeds, bbob problems) handed out over MPI
/// ranks, the next one to whichever rank finishes first; only with COMPCTL_WITH_MPI. Design: docs/mpi.md.
#include <nlohmann/json.hpp>
#include <vector>

#include "mpi_session.hpp"
#include "units.hpp"

namespace compctl {

/// Rank 0's executor: ranks 1..K-1 run one unit at a time each with the UnitRunner the program gave their
/// serve_evaluations (mpi_evaluator.hpp); rank 0 hands out units and takes in results.
class MpiUnitExecutor final : public UnitExecutor {
 public:
  /// On rank 0 of a session of at least 2 ranks (ConfigError otherwise). timeout_seconds > 0: a rank that
  /// holds a unit and sends nothing for this long ends the run with MpiWorkerLost (set it above the longest
  /// unit); 0: rely on the launcher, which ends the job when a rank dies.
  explicit MpiUnitExecutor(MpiSession& session, double timeout_seconds = 0.0);
  /// As UnitExecutor::run; also throws MpiWorkerLost when a rank is lost (the session is then broken).
  void run(const std::vector<nlohmann::json>& units, const UnitDone& done) override;
  /// {"name": "mpi", "ranks": K, "workers": K - 1, "timeout_seconds"}.
  nlohmann::json describe() const override;

 private:
  MpiSession& session_;
  double timeout_seconds_;
};

}  // namespace compctl
