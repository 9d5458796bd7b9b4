#pragma once
/// Why a run or an optimiser stopped: a coded reason with a message, as in libcmaes.
#include <string_view>

namespace compctl {

enum class StopReason {
  none,             ///< still running
  max_evaluations,  ///< evaluation budget used
  max_generations,  ///< generation budget used
  target_reached,   ///< best fitness <= target
  wall_time,        ///< wall-clock budget used
  callback,         ///< a generation callback asked to stop
  tolfun,           ///< fitness range below tolerance (and no restart left)
  tolx,             ///< step sizes below tolerance (and no restart left)
  condition,        ///< covariance condition number too large (and no restart left)
  stagnation,       ///< no progress over many generations (and no restart left)
  no_effect,        ///< steps no longer change the mean (and no restart left)
  converged,        ///< the optimiser reports convergence on its own criterion (e.g. NLopt's tolerances)
  optimizer_failed, ///< the optimiser reported a failure of its own
  interrupted,      ///< a stop was requested (core/stop.hpp); only state callbacks see it, run() then throws
};

/// One-line explanation of a reason, for logs and result files.
std::string_view stop_message(StopReason reason);
/// A short stable identifier ("max_evaluations"), as written to JSON.
std::string_view stop_name(StopReason reason);
/// Inverse of stop_name; throws StateError on an unknown name.
StopReason stop_from_name(std::string_view name);

}  // namespace compctl
