#pragma once
/// Task: what is optimised. A dimension, a search space, and evaluate() returning a fitness to minimise
/// (rewards are negated at this boundary and reported with their own sign by the task's own reports).
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>

#include "genotype.hpp"
#include "rng.hpp"
#include "search_space.hpp"

namespace compctl {

/// How a task may be used from several threads (the pagmo convention).
enum class ThreadSafety {
  none,      ///< evaluate only from one thread at a time
  basic,     ///< one copy per thread (clone()) is safe
  constant,  ///< evaluate() may be called concurrently on one object
};

/// What an evaluation knows of where it stands in the run. A noisy task draws its noise from rng(),
/// which depends on these three numbers alone, never on the thread or process that evaluates.
struct EvalContext {
  std::uint64_t seed = 0;
  std::uint64_t generation = 0;
  std::uint64_t index = 0;
  Rng rng() const { return Rng::stream(seed, generation, index); }
};

class Task {
 public:
  virtual ~Task() = default;

  /// The name under which the task registry builds it ("sphere", "fit:T4").
  virtual std::string name() const = 0;
  /// Search space: hard bounds and initial region. Its dimension is the genotype length.
  virtual SearchSpace search_space() const = 0;
  /// Fitness of x, to minimise. May throw; the evaluator reports the candidate's index with the message.
  virtual double evaluate(const Genotype& x, const EvalContext& context) const = 0;
  /// fitness[i] = evaluate(candidates[i], {first.seed, first.generation, first.index + i}), the same bits; a task
  /// that evaluates several candidates faster together overrides it. Evaluators hand it batch_size() at a time.
  virtual void evaluate_batch(std::span<const Genotype> candidates, const EvalContext& first,
                              std::span<double> fitness) const;
  /// How many candidates evaluate_batch() takes at once to gain from it (1: it gains nothing).
  virtual std::size_t batch_size() const { return 1; }
  virtual ThreadSafety thread_safety() const { return ThreadSafety::constant; }
  /// A copy, for evaluators that need one per thread (ThreadSafety::basic) or per process.
  virtual std::unique_ptr<Task> clone() const = 0;
  /// Everything needed to rebuild this task through the task registry: {"name": ..., settings...}.
  virtual nlohmann::json describe() const = 0;
  /// The optimal fitness when it is known (test functions), for success criteria.
  virtual std::optional<double> known_optimum() const { return std::nullopt; }

  Eigen::Index dimension() const { return search_space().dimension(); }
};

inline void Task::evaluate_batch(std::span<const Genotype> candidates, const EvalContext& first,
                                 std::span<double> fitness) const {
  for (std::size_t i = 0; i < candidates.size(); ++i)
    fitness[i] = evaluate(candidates[i], {first.seed, first.generation, first.index + i});
}

}  // namespace compctl
