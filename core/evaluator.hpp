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

/// How OpenMpEvaluator decides whether a batch is worth a parallel region (docs/openmp.md).
enum class Parallelism {
  measured,  ///< a region only when the batch's measured cost is well above the region's measured overhead
  always,    ///< a region for every batch of two or more candidates (tests; benchmarks of the overhead)
};

/// OpenMP threads with dynamic scheduling (episodes differ in cost). Tasks declared ThreadSafety::basic
/// get one clone per thread; ThreadSafety::none runs on one thread. A batch of one candidate, or one whose
/// cost (candidates times the measured cost of one) is below a few times the measured cost of opening a
/// region, runs on the calling thread: the results are the same bits either way.
class OpenMpEvaluator final : public Evaluator {
 public:
  /// Throws ConfigError when threads < 1.
  explicit OpenMpEvaluator(int threads = 2, Parallelism parallelism = Parallelism::measured);
  std::string name() const override { return "openmp"; }
  std::vector<double> evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                               std::uint64_t generation) override;
  nlohmann::json describe() const override;
  int threads() const { return threads_; }
  /// How many evaluate() calls opened a parallel region so far.
  std::uint64_t parallel_batches() const { return parallel_batches_; }
  /// The estimated cost of opening a region, in seconds (negative until measured).
  double region_seconds() const { return region_seconds_; }

 private:
  bool worth_a_region(std::size_t candidates, double candidate_seconds);
  void remember_cost(double seconds);

  int threads_;
  Parallelism parallelism_;
  std::uint64_t parallel_batches_ = 0;
  // Running estimates, in seconds (negative: not measured yet); the cost is that of timed_task_'s candidates.
  double region_seconds_ = -1.0;
  double candidate_seconds_ = -1.0;
  double last_cost_sample_ = -1.0;
  const Task* timed_task_ = nullptr;
};

/// First thing in a program's main: unless the user set OMP_WAIT_POLICY, sets it to passive (idle OpenMP
/// threads sleep instead of spinning on a core other work needs) and re-executes the program with the same
/// arguments, because GCC's libgomp reads its environment when it loads, before main (docs/openmp.md).
/// Returns when the policy was set already, or when the program cannot be re-executed (nothing changed).
void run_with_passive_openmp_wait(char** argv);

/// "serial" or "openmp" (threads used by the latter). Throws ConfigError naming the value otherwise.
std::unique_ptr<Evaluator> make_evaluator(const std::string& name, int threads);

}  // namespace compctl
