#include "fitting_trials.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <exception>

namespace compctl {

std::vector<ScenarioResult> fit_trials(const FittingExperiment& experiment, const std::string& scenario,
                                       const std::vector<std::uint64_t>& seeds, int threads,
                                       const TrialCallback& callback) {
  return fit_trials(experiment, scenario, seeds, threads, callback, {});
}

std::vector<ScenarioResult> fit_trials(const FittingExperiment& experiment, const std::string& scenario,
                                       const std::vector<std::uint64_t>& seeds, int threads,
                                       const TrialCallback& callback, const TrialsCheckpointing& checkpointing) {
  if (scenario != "scratch" && scenario != "pretrained")
    throw ConfigError("scenario", "'" + scenario + "'", "choose scratch or pretrained");
  if (threads < 1) throw ConfigError("threads", std::to_string(threads), "must be at least 1");
  if (!checkpointing.resume.empty() && checkpointing.resume.size() != seeds.size())
    throw ConfigError("resume", std::to_string(checkpointing.resume.size()) + " trial states",
                      "expected one per seed (" + std::to_string(seeds.size()) + ")");
  experiment.validate();
  std::vector<ScenarioResult> results(seeds.size());
  std::vector<std::exception_ptr> errors(seeds.size());
  const auto n = static_cast<std::int64_t>(seeds.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    try {
      SerialEvaluator evaluator;
      const std::uint64_t seed = seeds[k];
      TrialOptions options;
      if (callback)
        options.callback = [&callback, seed](std::size_t row, std::size_t task, const GenerationRecord& r,
                                             const Optimizer& o) { return callback(seed, row, task, r, o); };
      if (!checkpointing.resume.empty() && checkpointing.resume[k]) options.resume = &*checkpointing.resume[k];
      if (checkpointing.save) {
        options.save_every = checkpointing.save_every;
        options.save = [&checkpointing, k](const TrialState& s) { checkpointing.save(k, s); };
      }
      results[k] = fit_trial(experiment, scenario, evaluator, seed, options);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  return results;
}

}  // namespace compctl
