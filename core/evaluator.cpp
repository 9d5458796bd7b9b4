#include "evaluator.hpp"

#include <array>

#include <omp.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>

#include "error.hpp"

namespace compctl {
namespace {

using Clock = std::chrono::steady_clock;

// A region is opened only for batches that cost more than this many times a region's overhead.
constexpr double kRegionMargin = 4.0;
// Less than any region costs (waking a thread and meeting it at a barrier: microseconds on an idle machine),
// so work below a few times this never needs the overhead measured, which takes four regions.
constexpr double kCheapestRegion = 1e-6;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The region overhead follows the latest measurements but does not jump on one outlier.
void remember(double& estimate, double measured) {
  estimate = estimate < 0.0 ? measured : 0.75 * estimate + 0.25 * measured;
}

void evaluate_one(const Task& task, const Population& candidates, std::size_t k, const EvalContext& context,
                  std::vector<double>& fitness, std::vector<std::exception_ptr>& errors) noexcept {
  try {
    fitness[k] = task.evaluate(candidates[k], context);
  } catch (...) {
    errors[k] = std::current_exception();
  }
}

// Candidates [begin, end) in one evaluate_batch() call; if it throws, again one by one, so that each failing
// candidate reports its own index and message.
void evaluate_chunk(const Task& task, const Population& candidates, std::size_t begin, std::size_t end,
                    std::uint64_t seed, std::uint64_t generation, std::vector<double>& fitness,
                    std::vector<std::exception_ptr>& errors) noexcept {
  if (end - begin == 1) return evaluate_one(task, candidates, begin, {seed, generation, begin}, fitness, errors);
  try {
    task.evaluate_batch(std::span<const Genotype>(candidates).subspan(begin, end - begin), {seed, generation, begin},
                        std::span<double>(fitness).subspan(begin, end - begin));
  } catch (...) {
    for (std::size_t k = begin; k < end; ++k) evaluate_one(task, candidates, k, {seed, generation, k}, fitness, errors);
  }
}

// Candidates [begin, n) in chunks of the task's batch size.
void evaluate_chunks(const Task& task, const Population& candidates, std::size_t begin, std::uint64_t seed,
                     std::uint64_t generation, std::vector<double>& fitness,
                     std::vector<std::exception_ptr>& errors) noexcept {
  const std::size_t batch = std::max<std::size_t>(1, task.batch_size());
  for (std::size_t k = begin; k < candidates.size(); k += batch)
    evaluate_chunk(task, candidates, k, std::min(k + batch, candidates.size()), seed, generation, fitness, errors);
}

void rethrow_first(const std::vector<std::exception_ptr>& errors) {
  for (std::size_t i = 0; i < errors.size(); ++i)
    if (errors[i]) throw EvaluationError(i, exception_message(errors[i]));
}

}  // namespace

nlohmann::json Evaluator::describe() const { return {{"name", name()}, {"threads", 1}}; }

std::vector<double> SerialEvaluator::evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                                              std::uint64_t generation) {
  std::vector<double> fitness(candidates.size());
  std::vector<std::exception_ptr> errors(candidates.size());
  evaluate_chunks(task, candidates, 0, seed, generation, fitness, errors);
  rethrow_first(errors);
  return fitness;
}

OpenMpEvaluator::OpenMpEvaluator(int threads, Parallelism parallelism) : threads_(threads), parallelism_(parallelism) {
  if (threads < 1) throw ConfigError("threads", std::to_string(threads), "must be at least 1");
}

nlohmann::json OpenMpEvaluator::describe() const { return {{"name", name()}, {"threads", threads_}}; }

// A region pays for itself when the batch costs well above what opening one costs: with two threads the
// batch then takes overhead + cost / 2 instead of cost, so from cost = 2 * overhead on it is faster; the
// margin of 4 keeps noisy estimates (a loaded machine) on the safe side, at most 25 % of the gain lost.
bool OpenMpEvaluator::worth_a_region(std::size_t candidates, double candidate_seconds) {
  const double work = static_cast<double>(candidates) * candidate_seconds;
  if (work < kRegionMargin * kCheapestRegion) return false;  // no need to measure: no region is that cheap
  if (region_seconds_ < 0.0) {
    // The first region starts the threads; the median of the next three is the overhead of a region. Each
    // thread writes its slot, or the compiler may drop a region that does nothing.
    std::vector<int> arrived(static_cast<std::size_t>(threads_), 0);
    double samples[3];
    for (int r = -1; r < 3; ++r) {
      const auto start = Clock::now();
#pragma omp parallel num_threads(threads_)
      arrived[static_cast<std::size_t>(omp_get_thread_num())] += 1;
      if (r >= 0) samples[r] = seconds_since(start);
    }
    std::sort(std::begin(samples), std::end(samples));
    region_seconds_ = samples[1];
  }
  return work > kRegionMargin * region_seconds_;
}

// The cost of a candidate is the lower of the last two measurements: one batch during which this process
// was descheduled does not open regions for cheap work, and a task that got dearer is followed in two.
void OpenMpEvaluator::remember_cost(double seconds) {
  candidate_seconds_ = last_cost_sample_ < 0.0 ? seconds : std::min(seconds, last_cost_sample_);
  last_cost_sample_ = seconds;
}

std::vector<double> OpenMpEvaluator::evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                                              std::uint64_t generation) {
  const std::size_t n = candidates.size();
  std::vector<double> fitness(n);
  std::vector<std::exception_ptr> errors(n);
  const int threads = task.thread_safety() == ThreadSafety::none ? 1 : threads_;
  if (&task != timed_task_) {
    timed_task_ = &task;
    candidate_seconds_ = -1.0;
    last_cost_sample_ = -1.0;
  }
  // Timing is only needed where there is something to decide.
  const bool measure = threads > 1 && n >= 2 && parallelism_ == Parallelism::measured;
  std::size_t first = 0;  // candidates before this one are done
  if (measure && candidate_seconds_ < 0.0) {
    // No estimate for this task yet: candidates run on this thread, each timed, until what is left is worth
    // a region (after two for a slow task; never for a cheap one, whose batch is then done serially). The
    // fastest of them is the estimate: the first call of a task is often slow (cold caches, first-touch
    // memory), and this thread may be descheduled during one.
    auto last = Clock::now();
    double cheapest = std::numeric_limits<double>::infinity();
    do {
      evaluate_one(task, candidates, first, {seed, generation, first}, fitness, errors);
      ++first;
      const auto now = Clock::now();
      cheapest = std::min(cheapest, std::chrono::duration<double>(now - last).count());
      last = now;
    } while (first < n && (first < 2 || !worth_a_region(n - first, cheapest)));
    remember_cost(cheapest);
  }
  const std::size_t rest = n - first;
  const bool parallel = threads > 1 && rest >= 2 &&
                        (parallelism_ == Parallelism::always || (measure && worth_a_region(rest, candidate_seconds_)));

  if (!parallel) {
    const auto start = Clock::now();
    evaluate_chunks(task, candidates, first, seed, generation, fitness, errors);
    if (measure && rest > 0) remember_cost(seconds_since(start) / static_cast<double>(rest));
    rethrow_first(errors);
    return fitness;
  }

  ++parallel_batches_;
  // One copy per thread for tasks that hold mutable scratch state.
  std::vector<std::unique_ptr<Task>> copies;
  if (task.thread_safety() == ThreadSafety::basic)
    for (int t = 0; t < threads; ++t) copies.push_back(task.clone());
  std::vector<double> busy(static_cast<std::size_t>(threads), 0.0);  // each thread's time in the loop
  const std::size_t batch = std::max<std::size_t>(1, task.batch_size());
  const auto chunks = static_cast<std::int64_t>((rest + batch - 1) / batch);
  const auto region_start = Clock::now();
#pragma omp parallel num_threads(threads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const Task& mine = copies.empty() ? task : *copies[t];
    const auto start = Clock::now();
#pragma omp for schedule(dynamic, 1) nowait
    for (std::int64_t c = 0; c < chunks; ++c) {
      const std::size_t begin = first + static_cast<std::size_t>(c) * batch;
      evaluate_chunk(mine, candidates, begin, std::min(begin + batch, n), seed, generation, fitness, errors);
    }
    busy[t] = seconds_since(start);
  }
  const double wall = seconds_since(region_start);
  double total_busy = 0.0;
  for (double b : busy) total_busy += b;
  remember_cost(total_busy / static_cast<double>(rest));
  // What the region cost beyond perfectly shared work: starting, imbalance, waiting for a descheduled thread.
  remember(region_seconds_, std::max(0.0, wall - total_busy / static_cast<double>(threads)));
  rethrow_first(errors);
  return fitness;
}

void run_with_passive_openmp_wait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "passive", /*overwrite=*/0) != 0) return;
  // The program's own path, not /proc/self/exe: the process keeps its name (comm) in ps, top and pkill.
  std::array<char, 4096> self{};
  const ssize_t length = readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (length > 0) execv(self.data(), argv);  // returns only on failure
  unsetenv("OMP_WAIT_POLICY");               // this process's runtime runs with its default: say so in the environment
}

std::unique_ptr<Evaluator> make_evaluator(const std::string& name, int threads) {
  if (name == "serial") return std::make_unique<SerialEvaluator>();
  if (name == "openmp") return std::make_unique<OpenMpEvaluator>(threads);
  throw ConfigError("evaluator", "'" + name + "'", "unknown; choose serial or openmp");
}

}  // namespace compctl
