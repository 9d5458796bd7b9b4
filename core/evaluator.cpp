#include "evaluator.hpp"

#include <exception>
#include <nlohmann/json.hpp>
#include <omp.h>

#include "error.hpp"

namespace compctl {
namespace {

std::string message_of(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown exception";
  }
}

void rethrow_first(const std::vector<std::exception_ptr>& errors) {
  for (std::size_t i = 0; i < errors.size(); ++i)
    if (errors[i]) throw EvaluationError(i, message_of(errors[i]));
}

}  // namespace

nlohmann::json Evaluator::describe() const { return {{"name", name()}, {"threads", 1}}; }

std::vector<double> SerialEvaluator::evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                                              std::uint64_t generation) {
  std::vector<double> fitness(candidates.size());
  std::vector<std::exception_ptr> errors(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    try {
      fitness[i] = task.evaluate(candidates[i], {seed, generation, i});
    } catch (...) {
      errors[i] = std::current_exception();
    }
  }
  rethrow_first(errors);
  return fitness;
}

OpenMpEvaluator::OpenMpEvaluator(int threads) : threads_(threads) {
  if (threads < 1) throw ConfigError("threads", std::to_string(threads), "must be at least 1");
}

nlohmann::json OpenMpEvaluator::describe() const { return {{"name", name()}, {"threads", threads_}}; }

std::vector<double> OpenMpEvaluator::evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                                              std::uint64_t generation) {
  const auto n = static_cast<std::int64_t>(candidates.size());
  std::vector<double> fitness(candidates.size());
  std::vector<std::exception_ptr> errors(candidates.size());
  const int threads = task.thread_safety() == ThreadSafety::none ? 1 : threads_;
  // One copy per thread for tasks that hold mutable scratch state.
  std::vector<std::unique_ptr<Task>> copies;
  if (task.thread_safety() == ThreadSafety::basic)
    for (int t = 0; t < threads; ++t) copies.push_back(task.clone());

#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    try {
      const Task& mine = copies.empty() ? task : *copies[static_cast<std::size_t>(omp_get_thread_num())];
      fitness[k] = mine.evaluate(candidates[k], {seed, generation, k});
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  rethrow_first(errors);
  return fitness;
}

std::unique_ptr<Evaluator> make_evaluator(const std::string& name, int threads) {
  if (name == "serial") return std::make_unique<SerialEvaluator>();
  if (name == "openmp") return std::make_unique<OpenMpEvaluator>(threads);
  throw ConfigError("evaluator", "'" + name + "'", "unknown; choose serial or openmp");
}

}  // namespace compctl
