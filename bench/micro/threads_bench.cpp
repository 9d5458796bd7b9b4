// Two threads against one over whole runs of real optimisers, as `compctl optimize --threads 1|2` runs them:
// nlopt:LN_SBPLX and nlopt:GN_CRS2_LM (one candidate per batch), rbm-es and cma-es (a population per batch),
// on sphere-10 (nanoseconds per candidate) and on BusyTask (about 200 us per candidate). evaluator:openmp is
// OpenMpEvaluator; evaluator:before is the evaluator before issue 15 (a parallel region for every batch, even
// of one candidate), kept as the reference measured in the same run. Compare the real times of one optimiser
// and task. The program runs with OMP_WAIT_POLICY=passive unless the user set it; libgomp reads the policy
// when it loads, so run this once with OMP_WAIT_POLICY=passive (today's program) and once without it (the
// program before). Real time throughout: the work runs on several threads.
#include <benchmark/benchmark.h>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <memory>
#include <string>

#include "busy_task.hpp"

namespace {

// OpenMpEvaluator as it was: a region for every batch. The tasks here are thread-safe and never throw, so
// the clones and error collection of the real one are left out.
class RegionEveryBatchEvaluator final : public compctl::Evaluator {
 public:
  explicit RegionEveryBatchEvaluator(int threads) : threads_(threads) {}
  std::string name() const override { return "before"; }
  std::vector<double> evaluate(const compctl::Task& task, const compctl::Population& candidates, std::uint64_t seed,
                               std::uint64_t generation) override {
    const auto n = static_cast<std::int64_t>(candidates.size());
    std::vector<double> fitness(candidates.size());
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
    for (std::int64_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      fitness[k] = task.evaluate(candidates[k], {seed, generation, k});
    }
    return fitness;
  }

 private:
  int threads_;
};

void run_optimizer(benchmark::State& state, const std::string& optimizer, bool busy, int threads, bool before) {
  std::unique_ptr<compctl::Task> task;
  if (busy)
    task = std::make_unique<compctl::bench::BusyTask>();
  else
    task = std::make_unique<compctl::TestFunction>(compctl::TestFunctionKind::sphere, compctl::TestFunctionSettings{});
  compctl::RunOptions options;
  options.budget.max_evaluations = busy ? 200 : 5000;
  options.record_history = false;
  std::uint64_t evaluations = 0;
  for (auto _ : state) {
    const auto search = compctl::make_optimizer(optimizer, task->search_space(), nlohmann::json::object(), 1);
    std::unique_ptr<compctl::Evaluator> evaluator;
    if (before)
      evaluator = std::make_unique<RegionEveryBatchEvaluator>(threads);
    else
      evaluator = std::make_unique<compctl::OpenMpEvaluator>(threads);
    const compctl::RunResult result = compctl::run(*search, *task, *evaluator, options);
    evaluations += result.evaluations;
    benchmark::DoNotOptimize(result.best.fitness);
  }
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate);
}

}  // namespace

int main(int argc, char** argv) {
  compctl::register_builtin_optimizers();
  for (const char* task : {"sphere10", "busy200us"})
    for (const char* optimizer : {"nlopt:LN_SBPLX", "nlopt:GN_CRS2_LM", "rbm-es", "cma-es"})
      for (const auto& variant : {std::pair{1, false}, std::pair{2, false}, std::pair{2, true}}) {
        const int threads = variant.first;
        const bool before = variant.second;
        const std::string name = std::string("BM_Run/") + task + "/" + optimizer +
                                 "/threads:" + std::to_string(threads) + "/evaluator:" + (before ? "before" : "openmp");
        const bool busy = std::string(task) == "busy200us";
        benchmark::RegisterBenchmark(
            name.c_str(), [=](benchmark::State& state) { run_optimizer(state, optimizer, busy, threads, before); })
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
      }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
