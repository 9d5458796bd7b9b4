// Evaluator overhead, serial against OpenMP with 2 threads: on a task that costs next to nothing (sphere,
// n = 10), where only the overhead shows, and on a task of about 200 microseconds (a fixed amount of
// dependent arithmetic, the same for every candidate, so that its cost is a property of the code and not
// of a timer), where OpenMP should approach 2x. Populations of 16 and 64. Real time throughout: the work
// runs on several threads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <memory>

namespace {

// The fastest of --benchmark_repetitions: on a machine shared with other work, the least disturbed run.
double fastest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// 11800 passes over a 10-vector: 118000 dependent multiply-adds (no FMA: the build uses -ffp-contract=off),
// about 200 us of CPU time per evaluation on this project's machines (measured once, 130 us for 7680
// passes, and scaled); the benchmark reports the measured time per item as per_item.
constexpr int kBusyRepetitions = 11800;

class BusyTask final : public compctl::Task {
 public:
  std::string name() const override { return "busy"; }
  compctl::SearchSpace search_space() const override { return compctl::SearchSpace::unbounded(10, -4, 4); }
  double evaluate(const compctl::Genotype& x, const compctl::EvalContext&) const override {
    double acc = 0.0;
    for (int r = 0; r < kBusyRepetitions; ++r)
      for (Eigen::Index j = 0; j < x.size(); ++j) acc = acc * 0.999999 + x[j];
    return acc;
  }
  std::unique_ptr<compctl::Task> clone() const override { return std::make_unique<BusyTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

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
    task = std::make_unique<BusyTask>();
  else
    task = std::make_unique<compctl::TestFunction>(compctl::TestFunctionKind::sphere, compctl::TestFunctionSettings{});
  std::unique_ptr<compctl::Evaluator> evaluator;
  if (threads == 1)
    evaluator = std::make_unique<compctl::SerialEvaluator>();
  else
    evaluator = std::make_unique<compctl::OpenMpEvaluator>(threads);
  const compctl::Population pop = population(size);
  std::uint64_t generation = 0;
  for (auto _ : state) benchmark::DoNotOptimize(evaluator->evaluate(*task, pop, 1, generation++));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * size);
  state.counters["per_item"] = benchmark::Counter(static_cast<double>(state.iterations()) * size,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void shapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"pop", "threads"});
  for (int pop : {16, 64})
    for (int threads : {1, 2}) b->Args({pop, threads});
  b->UseRealTime();
  b->ComputeStatistics("min", fastest);
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Evaluate, false)->Name("BM_EvaluateSphere")->Apply(shapes)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_Evaluate, true)->Name("BM_EvaluateBusy200us")->Apply(shapes)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
