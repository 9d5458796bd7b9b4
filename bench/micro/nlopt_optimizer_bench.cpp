// The price of turning NLopt's callback into ask/tell: the same algorithm, seed and cheap objective (sphere,
// 10-D), once through nlopt_optimize() directly and once through NloptOptimizer, whose every evaluation is a
// switch into NLopt's fiber and back (docs/nlopt.md). Compare the evals/s counters of a pair from one run.
#include <benchmark/benchmark.h>
#include <nlopt.h>

#include <cmath>
#include <compctl/optimizers/nlopt_optimizer.hpp>
#include <vector>

namespace {

constexpr int kDimension = 10;
constexpr int kEvaluations = 20000;

double sphere(unsigned n, const double* x, double* /*gradient*/, void* /*data*/) {
  double s = 0.0;
  for (unsigned i = 0; i < n; ++i) s += x[i] * x[i];
  return s;
}

void direct(benchmark::State& state, nlopt_algorithm algorithm) {
  std::int64_t evaluations = 0;
  for (auto _ : state) {
    nlopt_opt opt = nlopt_create(algorithm, kDimension);
    const std::vector<double> lower(kDimension, -4.0), upper(kDimension, 4.0), step(kDimension, 2.0);
    nlopt_set_lower_bounds(opt, lower.data());
    nlopt_set_upper_bounds(opt, upper.data());
    nlopt_set_initial_step(opt, step.data());
    nlopt_set_min_objective(opt, sphere, nullptr);
    nlopt_set_maxeval(opt, kEvaluations);
    nlopt_srand(1);
    std::vector<double> x(kDimension, 1.5);
    double minf = 0.0;
    nlopt_optimize(opt, x.data(), &minf);
    evaluations += nlopt_get_numevals(opt);
    benchmark::DoNotOptimize(minf);
    nlopt_destroy(opt);
  }
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate);
}

void adapter(benchmark::State& state, const char* algorithm) {
  std::int64_t evaluations = 0;
  compctl::NloptParameters parameters;
  parameters.maxeval = kEvaluations;
  for (auto _ : state) {
    compctl::NloptOptimizer optimizer(algorithm, compctl::SearchSpace::box(kDimension, -4.0, 4.0), parameters, 1);
    while (optimizer.stop_reason() == compctl::StopReason::none) {
      const compctl::Population candidates = optimizer.ask();
      optimizer.tell(candidates, {candidates[0].squaredNorm()});
    }
    evaluations += static_cast<std::int64_t>(optimizer.evaluations());
    benchmark::DoNotOptimize(optimizer.best().fitness);
  }
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_CAPTURE(direct, LN_SBPLX, NLOPT_LN_SBPLX)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(adapter, LN_SBPLX, "LN_SBPLX")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(direct, GN_CRS2_LM, NLOPT_GN_CRS2_LM)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(adapter, GN_CRS2_LM, "GN_CRS2_LM")->UseRealTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
