// Evaluations per second of the function-fitting task (one evaluation = one 100-step rollout of the new
// sub-controller, the mixing of the frozen outputs, and the squared error): from scratch (B1, row 0) and
// T4 after the basis B1..B3 (row 3), one at a time, eight at a time (the batched kernel) and by decoding a whole
// controller; next to the 700 tanh (7 neurons x 100 steps) of one evaluation, by std::tanh and by each kernel.
#include <benchmark/benchmark.h>

#include <cmath>
#include <span>
#include <vector>

#include <compctl/core/rng.hpp>
#include <compctl/tasks/controllers/detail/rnn_batch.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>
#include <compctl/tasks/fitting_objective.hpp>

namespace compctl {
namespace {

CompositionalController basis_controller(std::size_t rows) {
  CompositionalController c(4.0);
  Rng rng(7);
  for (std::size_t k = 0; k < rows; ++k) {
    auto net = std::make_unique<RecurrentNetwork>();
    Eigen::VectorXd p(56);
    for (Eigen::Index i = 0; i < 56; ++i) p[i] = rng.uniform(-0.5, 0.5);
    net->set_parameters(p);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(k + 1));
    c.add_task(std::move(net), g);
  }
  return c;
}

Population genotypes(Eigen::Index n) {
  Rng rng(3);
  Population pop;
  for (int i = 0; i < 64; ++i) {
    Genotype x(n);
    for (Eigen::Index d = 0; d < n; ++d) x[d] = rng.uniform(-0.5, 0.5);
    pop.push_back(x);
  }
  return pop;
}

void run_bench(benchmark::State& state, std::size_t frozen, std::size_t task, bool decode) {
  const FunctionFitting objective({"B1", "B2", "B3", "T4"});
  LearnerSettings settings;
  const IncrementalTask problem(basis_controller(frozen), objective, task, RecurrentNetwork(), settings);
  const Population pop = genotypes(problem.dimension());
  std::size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const Genotype& x = pop[i++ % pop.size()];
    sum += decode ? problem.evaluate_by_decoding(x) : problem.evaluate(x, {});
  }
  benchmark::DoNotOptimize(sum);
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// One "evaluation" = the 700 tanh calls of a T4 evaluation (independent calls; the RNN has 7 per step).
void BM_TanhCallsOfOneEvaluation(benchmark::State& state) {
  Rng rng(5);
  std::vector<double> a(700);
  for (double& v : a) v = rng.uniform(-2.0, 2.0);
  double sum = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(a.data());
    for (double v : a) sum += std::tanh(v);
  }
  benchmark::DoNotOptimize(sum);
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// The same evaluations as BM_T4AfterBasis, eight at a time through evaluate_batch(), as the evaluators hand
// them to a task whose batch_size() is 8: the same bits, one network per vector lane.
void BM_T4AfterBasisBatched(benchmark::State& state) {
  const FunctionFitting objective({"B1", "B2", "B3", "T4"});
  LearnerSettings settings;
  const IncrementalTask problem(basis_controller(3), objective, 3, RecurrentNetwork(), settings);
  const Population pop = genotypes(problem.dimension());
  const std::size_t batch = problem.batch_size();
  std::vector<double> fitness(batch);
  std::size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    problem.evaluate_batch(std::span<const Genotype>(pop).subspan(i, batch), {}, fitness);
    i = (i + batch) % (pop.size() - batch + 1);
    for (double f : fitness) sum += f;
  }
  benchmark::DoNotOptimize(sum);
  state.counters["evals/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * batch), benchmark::Counter::kIsRate);
  state.counters["batch"] = static_cast<double>(batch);
}

// The 700 tanh of BM_TanhCallsOfOneEvaluation and the 8 rollouts of one batch, by each kernel the CPU runs
// (detail/rnn_batch.hpp); "chosen" marks the one matching_tanh_kernel() picks (the widest with std::tanh bits).
void BM_TanhKernel(benchmark::State& state) {
  const auto kernel = static_cast<detail::TanhKernel>(state.range(0));
  if (!detail::tanh_kernel_runs(kernel)) return state.SkipWithError("this CPU does not run the kernel");
  Rng rng(5);
  std::vector<double> a(700), y(700);
  for (double& v : a) v = rng.uniform(-2.0, 2.0);
  for (auto _ : state) {
    y = a;
    detail::tanh_block(y.data(), y.size(), kernel);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["chosen"] = kernel == detail::matching_tanh_kernel() ? 1 : 0;
}

void BM_RnnBatchKernel(benchmark::State& state) {
  const auto kernel = static_cast<detail::TanhKernel>(state.range(0));
  if (!detail::tanh_kernel_runs(kernel)) return state.SkipWithError("this CPU does not run the kernel");
  const Population pop = genotypes(56);
  Eigen::MatrixXd x(1, 100);
  for (Eigen::Index t = 0; t < 100; ++t) x(0, t) = std::cos(static_cast<double>(t) * 0.1256);
  std::vector<double> out(8 * 100);
  detail::RnnBatch batch;
  batch.inputs_data = x.data();
  batch.steps = 100;
  for (int c = 0; c < detail::kRnnBatch; ++c) {
    batch.parameters[c] = pop[static_cast<std::size_t>(c)].data();
    batch.outputs_data[c] = out.data() + 100 * c;
  }
  for (auto _ : state) {
    detail::respond7_batch(batch, kernel);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["evals/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * detail::kRnnBatch), benchmark::Counter::kIsRate);
}

// libm, avx2_fma, avx512_fma
BENCHMARK(BM_TanhKernel)->DenseRange(0, 2);
BENCHMARK(BM_RnnBatchKernel)->DenseRange(1, 2);

void BM_ScratchB1(benchmark::State& s) { run_bench(s, 0, 0, false); }
void BM_T4AfterBasis(benchmark::State& s) { run_bench(s, 3, 3, false); }
void BM_T4AfterBasisByDecoding(benchmark::State& s) { run_bench(s, 3, 3, true); }
BENCHMARK(BM_TanhCallsOfOneEvaluation);
BENCHMARK(BM_ScratchB1);
BENCHMARK(BM_T4AfterBasis);
BENCHMARK(BM_T4AfterBasisBatched);
BENCHMARK(BM_T4AfterBasisByDecoding);

}  // namespace
}  // namespace compctl

BENCHMARK_MAIN();
