#pragma once
/// Evaluator: computes the fitness of a batch of candidates. Every evaluator gives the same fitnesses,
/// bit for bit, whatever its thread or process count: a candidate's result depends only on the task, the
/// candidate and its EvalContext.
#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "genotype.hpp"
#include "task.hpp"

namespace compctl {

class Evaluator {
 public:
  virtual ~Evaluator() = default;
  /// "serial", "openmp".
  virtual std::string name() const = 0;
  /// Fitness of each candidate; candidate i is evaluated with EvalContext{seed, generation, i}. A task
  /// that throws makes this throw EvaluationError with the lowest failing index and the original message,
  /// after every other candidate has finished (never from inside a parallel region).
  virtual std::vector<double> evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                                       std::uint64_t generation) = 0;
  /// {"name": ..., "threads": ...}, written next to results.
  virtual nlohmann::json describe() const;
};

class SerialEvaluator final : public Evaluator {
 public:
  std::string name() const override { return "serial"; }
  std::vector<double> evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                               std::uint64_t generation) override;
};

/// OpenMP threads with dynamic scheduling (episodes differ in cost). Tasks declared ThreadSafety::basic
/// get one clone per thread; ThreadSafety::none runs on one thread.
class OpenMpEvaluator final : public Evaluator {
 public:
  /// Throws ConfigError when threads < 1.
  explicit OpenMpEvaluator(int threads = 2);
  std::string name() const override { return "openmp"; }
  std::vector<double> evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                               std::uint64_t generation) override;
  nlohmann::json describe() const override;
  int threads() const { return threads_; }

 private:
  int threads_;
};

/// "serial" or "openmp" (threads used by the latter). Throws ConfigError naming the value otherwise.
std::unique_ptr<Evaluator> make_evaluator(const std::string& name, int threads);

}  // namespace compctl
