#include "units.hpp"

#include <exception>

#include "error.hpp"
#include "stop.hpp"

namespace compctl {

UnitOutcome run_unit(const UnitRunner& runner, const nlohmann::json& unit) {
  UnitOutcome outcome;
  try {
    outcome.result = runner(unit);
  } catch (const Interrupted&) {
    outcome.interrupted = true;
  } catch (...) {
    outcome.error = exception_message(std::current_exception());
  }
  return outcome;
}

ThreadUnitExecutor::ThreadUnitExecutor(UnitRunner runner, int threads) : runner_(std::move(runner)), threads_(threads) {
  if (threads < 1) throw ConfigError("threads", std::to_string(threads), "must be at least 1");
}

void ThreadUnitExecutor::run(const std::vector<nlohmann::json>& units, const UnitDone& done) {
  const auto n = static_cast<std::int64_t>(units.size());
  std::exception_ptr failure;  // from done: no unit begins after it, and it is rethrown once all have ended
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
  for (std::int64_t j = 0; j < n; ++j) {
    bool go = false;
#pragma omp critical(compctl_unit_done)
    go = !failure && !stop_requested();
    if (!go) continue;
    const auto k = static_cast<std::size_t>(j);
    UnitOutcome outcome = run_unit(runner_, units[k]);
#pragma omp critical(compctl_unit_done)
    {
      if (!failure) {
        try {
          done(k, outcome);
        } catch (...) {
          failure = std::current_exception();
        }
      }
    }
  }
  if (failure) std::rethrow_exception(failure);
}

nlohmann::json ThreadUnitExecutor::describe() const { return {{"name", "threads"}, {"threads", threads_}}; }

nlohmann::json describe_units(const UnitExecutor& executor, int unit_threads) {
  nlohmann::json j = executor.describe();
  j["unit_threads"] = unit_threads;
  return j;
}

}  // namespace compctl
