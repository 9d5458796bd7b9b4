// Microbenchmarks of the Gaussian-Bernoulli RBM in double and in float: one batched Gibbs sweep (v -> h -> v),
// each half-step alone and one CD-1 update, next to a plain Eigen matrix product of the same shape (B x D times
// D x H) and the same scalar type timed in the same run, so that each result carries its ratio to the product
// rate this machine reaches (counter "of_gemm": a float row's is to the float product). The float product's
// row also gives its ratio to the double one ("of_double_gemm").
// Everything is single-threaded and timed in thread CPU time (Google Benchmark's default for rates, and
// our own clock for the ratio and the reference), so that other processes on a shared machine disturb the
// ratios less than they would wall time.
//
// Flops: 2 B D H per matrix product; a Gibbs sweep has 2 products, a CD-1 update 5 (data W, h0 W^T, v1 W,
// data^T p0, v1^T p1), each half-step 1. The random draws' share: NormalFill (B x D normals, the visible
// half-step's draws) alone, and SampleHidden / SampleVisible (one product and its draws) against the product.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <compctl/optimizers/detail/rbm_samplers.hpp>
#include <compctl/optimizers/gaussian_bernoulli_rbm.hpp>
#include <map>
#include <tuple>
#include <type_traits>
#include <vector>

namespace {

using compctl::BasicGaussianBernoulliRbm;
using compctl::CdSettings;
using compctl::GaussianBernoulliRbmConfig;
using compctl::Rng;

template <typename Scalar>
using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

double flops_per_product(const benchmark::State& state) {
  return 2.0 * static_cast<double>(state.range(0)) * static_cast<double>(state.range(1)) *
         static_cast<double>(state.range(2));
}

template <typename Scalar = double>
Matrix<Scalar> filled(Eigen::Index rows, Eigen::Index cols, double scale, std::uint64_t seed) {
  Eigen::MatrixXd m(rows, cols);
  Rng rng(seed);
  compctl::fill_standard_normal(rng, m);
  return (scale * m).cast<Scalar>();
}

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The reference: GFLOP/s of B x D times D x H in Scalar, measured once per shape over >= 0.3 s of CPU time.
template <typename Scalar = double>
double reference_gflops(Eigen::Index b, Eigen::Index d, Eigen::Index h) {
  static std::map<std::tuple<Eigen::Index, Eigen::Index, Eigen::Index>, double> cache;
  const auto key = std::make_tuple(b, d, h);
  if (const auto it = cache.find(key); it != cache.end()) return it->second;
  const Matrix<Scalar> x = filled<Scalar>(b, d, 1.0, 1), w = filled<Scalar>(d, h, 0.01, 2);
  Matrix<Scalar> out(b, h);
  // Repetitions per clock reading: the thread CPU clock is a system call here (no vDSO), so a batch must
  // take >= 10 ms for the reading to be negligible.
  std::int64_t batch = 1;
  while (true) {
    const double t0 = cpu_seconds();
    for (std::int64_t k = 0; k < batch; ++k) {
      out.noalias() = x * w;
      benchmark::DoNotOptimize(out.data());
    }
    if (cpu_seconds() - t0 >= 0.01) break;
    batch *= 2;
  }
  std::int64_t reps = 0;
  const double start = cpu_seconds();
  double seconds = 0.0;
  do {
    for (std::int64_t k = 0; k < batch; ++k) {
      out.noalias() = x * w;
      benchmark::DoNotOptimize(out.data());
    }
    reps += batch;
    seconds = cpu_seconds() - start;
  } while (seconds < 0.3);
  const double gflops = 2.0 * static_cast<double>(b * d * h) * static_cast<double>(reps) / seconds * 1e-9;
  cache[key] = gflops;
  return gflops;
}

template <typename Scalar>
void add_counters(benchmark::State& state, double flops_per_iteration) {
  const double iterations = static_cast<double>(state.iterations());
  state.counters["samples/s"] =
      benchmark::Counter(static_cast<double>(state.range(0)) * iterations, benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(flops_per_iteration * iterations * 1e-9, benchmark::Counter::kIsRate);
  state.counters["ref_GFLOP/s"] = reference_gflops<Scalar>(state.range(0), state.range(1), state.range(2));
}

// "of_gemm" = achieved GFLOP/s / ref_GFLOP/s. Google Benchmark forms rates only when reporting, so the
// ratio uses our own CPU clock around the timing loop.
template <typename Scalar>
void add_ratio(benchmark::State& state, double flops_per_iteration, double seconds) {
  const double achieved = flops_per_iteration * static_cast<double>(state.iterations()) / seconds * 1e-9;
  state.counters["of_gemm"] = achieved / reference_gflops<Scalar>(state.range(0), state.range(1), state.range(2));
  if constexpr (!std::is_same_v<Scalar, double>)
    state.counters["of_double_gemm"] =
        achieved / reference_gflops<double>(state.range(0), state.range(1), state.range(2));
}

template <typename Scalar>
BasicGaussianBernoulliRbm<Scalar> make_rbm(int d, int h) {
  GaussianBernoulliRbmConfig config;
  config.visible = d;
  config.hidden = h;
  config.variance = 1.0;
  BasicGaussianBernoulliRbm<Scalar> rbm(config);
  Rng rng(3);
  rbm.initialize(rng, 0.01);
  return rbm;
}

template <typename Scalar>
void BM_GibbsStep(benchmark::State& state) {
  const auto b = state.range(0), d = state.range(1), h = state.range(2);
  const auto rbm = make_rbm<Scalar>(static_cast<int>(d), static_cast<int>(h));
  Matrix<Scalar> v = filled<Scalar>(b, d, 1.0, 4), hidden(b, h);
  Rng rng(5);
  reference_gflops<Scalar>(b, d, h);
  const double start = cpu_seconds();
  for (auto _ : state) {
    rbm.gibbs_step(v, hidden, rng);
    benchmark::DoNotOptimize(v.data());
  }
  const double seconds = cpu_seconds() - start;
  add_counters<Scalar>(state, 2.0 * flops_per_product(state));
  add_ratio<Scalar>(state, 2.0 * flops_per_product(state), seconds);
}

// The two halves of a Gibbs sweep alone, each against one product of the sweep's shape: the hidden
// half-step (v W, the bias, B x H Bernoulli draws) and the visible half-step (h W^T, B x D normals).
template <typename Scalar>
void BM_SampleHidden(benchmark::State& state) {
  const auto b = state.range(0), d = state.range(1), h = state.range(2);
  const auto rbm = make_rbm<Scalar>(static_cast<int>(d), static_cast<int>(h));
  const Matrix<Scalar> v = filled<Scalar>(b, d, 1.0, 4);
  Matrix<Scalar> hidden(b, h);
  Rng rng(5);
  reference_gflops<Scalar>(b, d, h);
  const double start = cpu_seconds();
  for (auto _ : state) {
    rbm.sample_hidden(v, rng, hidden);
    benchmark::DoNotOptimize(hidden.data());
  }
  const double seconds = cpu_seconds() - start;
  add_counters<Scalar>(state, flops_per_product(state));
  add_ratio<Scalar>(state, flops_per_product(state), seconds);
}

template <typename Scalar>
void BM_SampleVisible(benchmark::State& state) {
  const auto b = state.range(0), d = state.range(1), h = state.range(2);
  const auto rbm = make_rbm<Scalar>(static_cast<int>(d), static_cast<int>(h));
  Matrix<Scalar> hidden = (filled(b, h, 1.0, 4).array() > 0.0).cast<Scalar>(), v(b, d);
  Rng rng(5);
  reference_gflops<Scalar>(b, d, h);
  const double start = cpu_seconds();
  for (auto _ : state) {
    rbm.sample_visible(hidden, rng, v);
    benchmark::DoNotOptimize(v.data());
  }
  const double seconds = cpu_seconds() - start;
  add_counters<Scalar>(state, flops_per_product(state));
  add_ratio<Scalar>(state, flops_per_product(state), seconds);
}

template <typename Scalar>
void BM_Cd1Update(benchmark::State& state) {
  const auto b = state.range(0), d = state.range(1), h = state.range(2);
  auto rbm = make_rbm<Scalar>(static_cast<int>(d), static_cast<int>(h));
  const Matrix<Scalar> data = filled<Scalar>(b, d, 1.0, 6);
  CdSettings cd;
  cd.learning_rate = 1e-6;  // keeps the model where it is over millions of updates
  cd.momentum = 0.5;
  Rng rng(7);
  reference_gflops<Scalar>(b, d, h);
  const double start = cpu_seconds();
  for (auto _ : state) {
    rbm.cd_update(data, cd, rng);
    benchmark::DoNotOptimize(rbm.weights().data());
  }
  const double seconds = cpu_seconds() - start;
  add_counters<Scalar>(state, 5.0 * flops_per_product(state));
  add_ratio<Scalar>(state, 5.0 * flops_per_product(state), seconds);
}

template <typename Scalar>
void BM_Gemm(benchmark::State& state) {
  const auto b = state.range(0), d = state.range(1), h = state.range(2);
  const Matrix<Scalar> x = filled<Scalar>(b, d, 1.0, 1), w = filled<Scalar>(d, h, 0.01, 2);
  Matrix<Scalar> out(b, h);
  reference_gflops<Scalar>(b, d, h);
  const double start = cpu_seconds();
  for (auto _ : state) {
    out.noalias() = x * w;
    benchmark::DoNotOptimize(out.data());
  }
  const double seconds = cpu_seconds() - start;
  add_counters<Scalar>(state, flops_per_product(state));
  add_ratio<Scalar>(state, flops_per_product(state), seconds);
}

// The visible half-step's random draws alone: B x D normals (double: the ziggurat; float: Box-Muller).
template <typename Scalar>
void BM_NormalFill(benchmark::State& state) {
  Matrix<Scalar> z(state.range(0), state.range(1));
  Rng rng(8);
  for (auto _ : state) {
    compctl::fill_standard_normal(rng, z);
    benchmark::DoNotOptimize(z.data());
  }
  state.counters["normals/s"] = benchmark::Counter(
      static_cast<double>(z.size()) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Core's scalar polar-method normal, for comparison with the ziggurat.
void BM_RngNormalPolar(benchmark::State& state) {
  Eigen::MatrixXd z(state.range(0), state.range(1));
  Rng rng(8);
  for (auto _ : state) {
    for (Eigen::Index k = 0; k < z.size(); ++k) z.data()[k] = rng.normal();
    benchmark::DoNotOptimize(z.data());
  }
  state.counters["normals/s"] = benchmark::Counter(
      static_cast<double>(z.size()) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Each build of the vector kernels (portable, AVX2, AVX-512: optimizers/detail/rbm_samplers.hpp) on 2560 draws,
// the paper's batch of 256 chains x 10 units: double normals and double Bernoulli draws (at pre-activation 0.3).
// The builds give the same bits; these show what the wider ones gain on this CPU.
template <compctl::detail::SamplerBuild kBuild>
void BM_SamplerBuild(benchmark::State& state) {
  if (!compctl::detail::sampler_build_runs(kBuild)) {
    state.SkipWithError("this CPU does not run this build");
    return;
  }
  const bool normals = state.range(0) == 0;
  std::vector<double> out(2560);
  Rng rng(9);
  for (auto _ : state) {
    if (normals) {
      compctl::detail::standard_normals(rng, out.data(), out.size(), kBuild);
    } else {
      std::fill(out.begin(), out.end(), 0.3);
      compctl::detail::bernoulli_from_preactivation(out.data(), out.size(), rng, kBuild);
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["draws/s"] = benchmark::Counter(
      static_cast<double>(out.size()) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void shapes(benchmark::internal::Benchmark* b) {
  for (const auto& [d, h] : {std::pair{10, 10}, {64, 32}, {256, 128}, {1024, 256}})
    for (int batch : {1, 9, 64, 256}) b->Args({batch, d, h});
  b->ArgNames({"B", "D", "H"});
}

void fill_shapes(benchmark::internal::Benchmark* b) {
  for (int d : {10, 64, 256, 1024})
    for (int batch : {1, 9, 64, 256}) b->Args({batch, d});
  b->ArgNames({"B", "D"});
}

BENCHMARK(BM_GibbsStep<double>)->Apply(shapes);
BENCHMARK(BM_SampleHidden<double>)->Apply(shapes);
BENCHMARK(BM_SampleVisible<double>)->Apply(shapes);
BENCHMARK(BM_Cd1Update<double>)->Apply(shapes);
BENCHMARK(BM_Gemm<double>)->Apply(shapes);
BENCHMARK(BM_GibbsStep<float>)->Apply(shapes);
BENCHMARK(BM_SampleHidden<float>)->Apply(shapes);
BENCHMARK(BM_SampleVisible<float>)->Apply(shapes);
BENCHMARK(BM_Cd1Update<float>)->Apply(shapes);
BENCHMARK(BM_Gemm<float>)->Apply(shapes);
BENCHMARK(BM_NormalFill<double>)->Apply(fill_shapes);
BENCHMARK(BM_NormalFill<float>)->Apply(fill_shapes);
BENCHMARK(BM_RngNormalPolar)->Apply(fill_shapes);
BENCHMARK(BM_SamplerBuild<compctl::detail::SamplerBuild::portable>)->ArgName("bernoulli")->Arg(0)->Arg(1);
BENCHMARK(BM_SamplerBuild<compctl::detail::SamplerBuild::avx2>)->ArgName("bernoulli")->Arg(0)->Arg(1);
BENCHMARK(BM_SamplerBuild<compctl::detail::SamplerBuild::avx512>)->ArgName("bernoulli")->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
