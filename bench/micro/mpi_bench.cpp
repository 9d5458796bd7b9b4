// MPI evaluation: snake-episode throughput (snake-table:left, 32 candidates a batch, turning episodes of
// uneven length) with 1 rank (serial; OpenMP for reference), 2 ranks (1 worker) and 3 ranks (2 workers),
// with 1 or 2 threads per worker, as speed-up over serial measured in the same run; and the message
// overhead per candidate, from a task that costs next to nothing (sphere, n = 56) through the MPI evaluator
// against serial, with one candidate per message and with the automatic choice; and the cost of handing out a
// study's unit (MpiUnitExecutor) that does nothing, against running it on one thread. Run it as one MPI job:
//   OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpiexec --oversubscribe -n 3 build/bench/bench_mpi
// Rank 0 runs the benchmarks; the others serve. Benchmarks that need more ranks than there are are skipped.
#ifndef COMPCTL_HAVE_MPI
#include <cstdio>

int main() {
  std::puts("bench_mpi: compctl was built without MPI (COMPCTL_WITH_MPI=OFF); nothing to measure");
  return 0;
}
#else
#include <benchmark/benchmark.h>

#include <chrono>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/mpi_evaluator.hpp>
#include <compctl/core/mpi_session.hpp>
#include <compctl/core/mpi_units.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/core/units.hpp>
#include <compctl/tasks/registry.hpp>
#include <memory>
#include <string>

namespace {

using namespace compctl;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kBatch = 32;

Population population(const Task& task, std::size_t size) {
  Rng rng(2024);
  const SearchSpace space = task.search_space();
  Population p;
  for (std::size_t k = 0; k < size; ++k) {
    Genotype x(space.dimension());
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.uniform(space.init_lower[i], space.init_upper[i]);
    p.push_back(x);
  }
  return p;
}

const Task& snake() {
  static const std::unique_ptr<Task> task = make_task("snake-table:left", {});
  return *task;
}

const Task& sphere() {
  static const std::unique_ptr<Task> task = make_task("sphere", {{"dimension", 56}});
  return *task;
}

// Seconds per batch of the serial evaluator, measured by the serial benchmark of the same task (which runs
// first), so that every other benchmark reports its speed-up or overhead against it.
double serial_seconds[2] = {0.0, 0.0};

enum Which { kSnake = 0, kSphere = 1 };

// Times batches of kBatch; the first batch (before timing) lets the MPI evaluator measure the cost and send
// the task. Generations advance so that no two batches are the same evaluation.
void measure(benchmark::State& state, Evaluator& evaluator, Which which) {
  const Task& task = which == kSnake ? snake() : sphere();
  const Population p = population(task, kBatch);
  std::uint64_t generation = 0;
  benchmark::DoNotOptimize(evaluator.evaluate(task, p, 1, generation++));
  const auto start = Clock::now();
  for (auto _ : state) benchmark::DoNotOptimize(evaluator.evaluate(task, p, 1, generation++));
  const double per_batch =
      std::chrono::duration<double>(Clock::now() - start).count() / static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kBatch));
  if (evaluator.name() == "serial") serial_seconds[which] = per_batch;
  if (serial_seconds[which] > 0.0 && evaluator.name() != "serial") {
    if (which == kSnake) state.counters["speedup"] = serial_seconds[which] / per_batch;
    if (which == kSphere)
      state.counters["overhead_us_per_candidate"] =
          (per_batch - serial_seconds[which]) / static_cast<double>(kBatch) * 1e6;
  }
}

void BM_Serial(benchmark::State& state, Which which) {
  SerialEvaluator evaluator;
  measure(state, evaluator, which);
}

void BM_OpenMp(benchmark::State& state, Which which) {
  OpenMpEvaluator evaluator(static_cast<int>(state.range(0)));
  measure(state, evaluator, which);
}

// range(0): ranks (workers + 1), range(1): threads per worker, range(2): candidates per message (0: auto).
void BM_Mpi(benchmark::State& state, Which which) {
  MpiSession& session = *MpiSession::current();
  const int ranks = static_cast<int>(state.range(0));
  if (ranks > session.size()) {
    state.SkipWithError("needs more MPI ranks; run under mpiexec -n 3");
    return;
  }
  MpiEvaluatorSettings settings;
  settings.workers = ranks - 1;
  settings.threads = static_cast<int>(state.range(1));
  settings.candidates_per_message = static_cast<std::size_t>(state.range(2));
  MpiEvaluator evaluator(session, settings);
  measure(state, evaluator, which);
  state.counters["per_message"] = static_cast<double>(evaluator.candidates_per_message(kBatch));
}

// A unit that does nothing: what is left is the hand-over (a message each way and the JSON text).
nlohmann::json empty_unit(const nlohmann::json& unit) { return unit.at("index"); }

std::vector<nlohmann::json> empty_units() {
  std::vector<nlohmann::json> units;
  for (int k = 0; k < 256; ++k) units.push_back({{"kind", "empty"}, {"index", k}});
  return units;
}

// 256 empty units a pass; time per unit = time / 256.
void BM_UnitsOnOneThread(benchmark::State& state) {
  const auto units = empty_units();
  ThreadUnitExecutor executor(empty_unit, 1);
  for (auto _ : state) executor.run(units, [](std::size_t, UnitOutcome& o) { benchmark::DoNotOptimize(o.result); });
  state.counters["units_per_s"] = benchmark::Counter(256.0 * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_UnitsOverMpi(benchmark::State& state) {
  MpiSession& session = *MpiSession::current();
  if (session.size() < 2) {
    state.SkipWithError("needs 2 ranks or more");
    return;
  }
  const auto units = empty_units();
  MpiUnitExecutor executor(session);
  for (auto _ : state) executor.run(units, [](std::size_t, UnitOutcome& o) { benchmark::DoNotOptimize(o.result); });
  state.counters["units_per_s"] = benchmark::Counter(256.0 * state.iterations(), benchmark::Counter::kIsRate);
}

void register_benchmarks() {
  benchmark::RegisterBenchmark("BM_UnitsOnOneThread", BM_UnitsOnOneThread)
      ->Unit(benchmark::kMicrosecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_UnitsOverMpi", BM_UnitsOverMpi)->Unit(benchmark::kMicrosecond)->UseRealTime();
  using benchmark::RegisterBenchmark;
  RegisterBenchmark("BM_SnakeSerial", BM_Serial, kSnake)->Unit(benchmark::kMillisecond)->UseRealTime();
  RegisterBenchmark("BM_SnakeOpenMp", BM_OpenMp, kSnake)
      ->ArgName("threads")
      ->Arg(2)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  auto* snake_mpi = RegisterBenchmark("BM_SnakeMpi", BM_Mpi, kSnake);
  snake_mpi->ArgNames({"ranks", "threads", "per_message"})->Unit(benchmark::kMillisecond)->UseRealTime();
  for (int ranks : {2, 3})
    for (int threads : {1, 2}) snake_mpi->Args({ranks, threads, 0});

  RegisterBenchmark("BM_SphereSerial", BM_Serial, kSphere)->Unit(benchmark::kMicrosecond)->UseRealTime();
  auto* sphere_mpi = RegisterBenchmark("BM_SphereMpi", BM_Mpi, kSphere);
  sphere_mpi->ArgNames({"ranks", "threads", "per_message"})->Unit(benchmark::kMicrosecond)->UseRealTime();
  for (int ranks : {2, 3})
    for (int per_message : {1, 0}) sphere_mpi->Args({ranks, 1, per_message});
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession session;
  if (session.rank() > 0) return serve_evaluations(session, task_from_description, empty_unit);
  benchmark::Initialize(&argc, argv);
  register_benchmarks();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  stop_evaluation_workers(session, 0);
  return 0;
}
#endif
