// The snake's costs: one episode (120 control steps of 10 physics substeps), and a population of 16
// episodes through the serial and the OpenMP evaluator, whose ratio is the parallel speed-up.
#include <benchmark/benchmark.h>
#include <numbers>
#include <vector>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/snake_episode.hpp>
#include <compctl/tasks/snake_table_task.hpp>

namespace {

using namespace compctl;

void BM_SnakeEpisode(benchmark::State& state) {
  const std::vector<double> R(8, 30.0 * std::numbers::pi / 180.0), X(8, 0.0);
  SnakeEpisodeSettings settings;
  settings.record_trajectories = false;
  for (auto _ : state) {
    SnakeEpisodeResult r = run_snake_episode(SnakeDefinition{}, CpgSettings{}, settings, R, X, SnakeStyle::straight);
    benchmark::DoNotOptimize(r.reward);
  }
  state.counters["episodes/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SnakeEpisode)->Unit(benchmark::kMillisecond)->UseRealTime();

// Straight episodes always run the full 120 steps, so every candidate costs about the same.
Population population(int size) {
  Rng rng(2024);
  Population p;
  for (int k = 0; k < size; ++k) {
    Genotype x(16);
    for (int i = 0; i < 16; ++i) x[i] = rng.uniform(-2.0, 2.0);
    p.push_back(x);
  }
  return p;
}

void population_bench(benchmark::State& state, Evaluator& evaluator) {
  const SnakeTableTask task(SnakeStyle::straight);
  const Population candidates = population(16);
  std::uint64_t generation = 0;
  for (auto _ : state) {
    std::vector<double> f = evaluator.evaluate(task, candidates, 7, generation++);
    benchmark::DoNotOptimize(f.data());
  }
  state.counters["episodes/s"] =
      benchmark::Counter(16.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_SnakePopulation16_Serial(benchmark::State& state) {
  SerialEvaluator evaluator;
  population_bench(state, evaluator);
}
BENCHMARK(BM_SnakePopulation16_Serial)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SnakePopulation16_OpenMp2(benchmark::State& state) {
  OpenMpEvaluator evaluator(2);
  population_bench(state, evaluator);
}
BENCHMARK(BM_SnakePopulation16_OpenMp2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
