// Evaluator overhead, serial against OpenMP with 2 threads: on a task that costs next to nothing (sphere,
// n = 10), where only the overhead shows and the measured evaluator should stay serial, and on a task of
// about 200 microseconds (BusyTask), where OpenMP should approach 2x. Populations of 1, 16 and 64; region:1
// is Parallelism::always (a region for every batch of two or more), the cost the measurement avoids. Real
// time throughout: the work runs on several threads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <memory>

#include "busy_task.hpp"

namespace {

// The fastest of --benchmark_repetitions: on a machine shared with other work, the least disturbed run.
double fastest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

compctl::Population population(int size) {
  compctl::Rng rng(7);
  compctl::Population pop;
  for (int k = 0; k < size; ++k) {
    compctl::Genotype x(10);
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.uniform(-4.0, 4.0);
    pop.push_back(x);
  }
  return pop;
}

template <bool Busy>
void BM_Evaluate(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  std::unique_ptr<compctl::Task> task;
  if constexpr (Busy)
    task = std::make_unique<compctl::bench::BusyTask>();
  else
    task = std::make_unique<compctl::TestFunction>(compctl::TestFunctionKind::sphere, compctl::TestFunctionSettings{});
  const auto parallelism = state.range(2) == 1 ? compctl::Parallelism::always : compctl::Parallelism::measured;
  std::unique_ptr<compctl::Evaluator> evaluator;
  if (threads == 1)
    evaluator = std::make_unique<compctl::SerialEvaluator>();
  else
    evaluator = std::make_unique<compctl::OpenMpEvaluator>(threads, parallelism);
  const compctl::Population pop = population(size);
  std::uint64_t generation = 0;
  for (auto _ : state) benchmark::DoNotOptimize(evaluator->evaluate(*task, pop, 1, generation++));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * size);
  state.counters["per_item"] = benchmark::Counter(static_cast<double>(state.iterations()) * size,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void shapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"pop", "threads", "region"});
  for (int pop : {1, 16, 64}) {
    b->Args({pop, 1, 0});
    b->Args({pop, 2, 0});
    b->Args({pop, 2, 1});
  }
  b->UseRealTime();
  b->ComputeStatistics("min", fastest);
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Evaluate, false)->Name("BM_EvaluateSphere")->Apply(shapes)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_Evaluate, true)->Name("BM_EvaluateBusy200us")->Apply(shapes)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
