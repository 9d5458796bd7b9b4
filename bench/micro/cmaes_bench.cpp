// The cost of one CMA-ES generation (ask + tell, sphere computed inline so that the fitness costs next to
// nothing) at n = 10, 40, 200, 500, full and separable; and, where pagmo is installed, pagmo::cmaes on the
// same problems with the same lambda in the same binary, so that the ratio is measured in one run.
//
// Both sides run kGenerations generations per benchmark iteration; the "per_generation" counter is the
// time of one. pagmo evolves with ftol = xtol = 0 and memory = true, so it neither stops nor reinitialises
// between calls; its per-call set-up (weights, n x n buffers) is amortised over the kGenerations.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <compctl/optimizers/cmaes.hpp>
#include <memory>
#include <vector>

#ifdef COMPCTL_HAVE_PAGMO
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#endif

namespace {

// The fastest of --benchmark_repetitions: on a machine shared with other work, the least disturbed run.
double fastest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

constexpr int kGenerations = 10;

std::unique_ptr<compctl::Cmaes> make_cmaes(int n, bool separable, std::uint64_t seed) {
  compctl::CmaesParameters p = compctl::CmaesParameters::preset("cma-es-plain");
  p.separable = separable;
  // Every stop criterion off but the numerical ones: the benchmark times generations, not a run.
  p.tolfun = 0.0;
  p.tolx = 0.0;
  p.tolflatfitness = 1000000000;
  p.tolstagnation = 1000000000;
  p.tolconditioncov = INFINITY;
  return std::make_unique<compctl::Cmaes>(compctl::SearchSpace::unbounded(n, -4.0, 4.0), p, seed, "cma-es-plain");
}

void BM_CompctlCmaes(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool separable = state.range(1) != 0;
  std::uint64_t seed = 1;
  auto cmaes = make_cmaes(n, separable, seed);
  std::vector<double> f;
  for (auto _ : state) {
    for (int g = 0; g < kGenerations; ++g) {
      if (cmaes->stop_reason() != compctl::StopReason::none) {
        // Converged to the last bits of the sphere (no_effect): a fresh run, outside the timing.
        state.PauseTiming();
        cmaes = make_cmaes(n, separable, ++seed);
        state.ResumeTiming();
      }
      const compctl::Population pop = cmaes->ask();
      f.resize(pop.size());
      for (std::size_t k = 0; k < pop.size(); ++k) f[k] = pop[k].squaredNorm();
      cmaes->tell(pop, f);
    }
  }
  const double generations = static_cast<double>(state.iterations()) * kGenerations;
  state.counters["lambda"] = cmaes->population_size();
  state.counters["per_generation"] =
      benchmark::Counter(generations, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetItemsProcessed(static_cast<std::int64_t>(generations) * cmaes->population_size());
}

#ifdef COMPCTL_HAVE_PAGMO
// pagmo::cmaes takes its population from the caller: the CMA-ES default 4 + floor(3 ln n), as compctl uses.
int default_lambda(int n) { return 4 + static_cast<int>(std::floor(3.0 * std::log(static_cast<double>(n)))); }

struct PagmoSphere {
  unsigned n = 10;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    double s = 0.0;
    for (double v : x) s += v * v;
    return {s};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(n, -4.0), pagmo::vector_double(n, 4.0)};
  }
};

void BM_PagmoCmaes(benchmark::State& state) {
  const auto n = static_cast<unsigned>(state.range(0));
  const auto lambda = static_cast<unsigned>(default_lambda(static_cast<int>(n)));
  pagmo::population pop{pagmo::problem{PagmoSphere{n}}, lambda, 1u};
  // gen, cc, cs, c1, cmu (auto), sigma0, ftol, xtol, memory, force_bounds, seed
  const pagmo::cmaes algorithm(kGenerations, -1, -1, -1, -1, 0.5, 0.0, 0.0, true, false, 1u);
  for (auto _ : state) pop = algorithm.evolve(pop);
  const double generations = static_cast<double>(state.iterations()) * kGenerations;
  state.counters["lambda"] = lambda;
  state.counters["per_generation"] =
      benchmark::Counter(generations, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetItemsProcessed(static_cast<std::int64_t>(generations) * lambda);
}
#endif

// Large n need a few eigendecompositions (every ~1 / (10 n (c1 + cmu)) generations) inside the timing.
void dimensions(benchmark::internal::Benchmark* b, bool with_separable) {
  for (int n : {10, 40, 200, 500})
    for (int sep : {0, 1})
      if (sep == 0 || with_separable) b->Args({n, sep});
  b->ComputeStatistics("min", fastest);
}

}  // namespace

BENCHMARK(BM_CompctlCmaes)
    ->ArgNames({"n", "sep"})
    ->Apply([](benchmark::internal::Benchmark* b) { dimensions(b, true); })
    ->Unit(benchmark::kMicrosecond);
#ifdef COMPCTL_HAVE_PAGMO
BENCHMARK(BM_PagmoCmaes)
    ->ArgNames({"n", "sep"})
    ->Apply([](benchmark::internal::Benchmark* b) { dimensions(b, false); })
    ->Unit(benchmark::kMicrosecond);
#endif

BENCHMARK_MAIN();
