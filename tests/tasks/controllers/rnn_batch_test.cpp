#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/controllers/detail/rnn_batch.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <vector>

namespace compctl {
namespace {

using detail::TanhKernel;

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

// Arguments from every branch of glibc's tanh and expm1: uniform over the saturation range and around 1,
// spread over binades down to subnormals, and the special values.
std::vector<double> tanh_arguments() {
  Rng rng(11);
  std::vector<double> x;
  for (int i = 0; i < 100000; ++i) {
    x.push_back(rng.uniform(-3.0, 3.0));
    x.push_back(rng.uniform(-30.0, 30.0));
    x.push_back(std::ldexp(rng.uniform(1.0, 2.0), static_cast<int>(rng.uniform(-70.0, 6.0))) *
                (rng.uniform() < 0.5 ? -1.0 : 1.0));
  }
  for (double v : {0.0, -0.0, 1e-310, -1e-310, 0x1p-55, 1.0, 22.0, 1e300, std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()})
    x.push_back(v);
  return x;
}

TEST(TanhKernel, TheChosenKernelGivesStdTanhBits) {
  const TanhKernel kernel = detail::matching_tanh_kernel();
  ASSERT_TRUE(detail::tanh_kernel_runs(kernel));
  const std::vector<double> x = tanh_arguments();
  // Every length, so that the tails shorter than a vector are covered.
  for (std::size_t n : {std::size_t{1}, std::size_t{7}, std::size_t{9}, x.size()}) {
    std::vector<double> y(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
    detail::tanh_block(y.data(), n, kernel);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (bits(y[i]) != bits(std::tanh(x[i])) && !(std::isnan(y[i]) && std::isnan(x[i]))) ++differ;
    EXPECT_EQ(differ, 0u) << "n = " << n << ", kernel " << static_cast<int>(kernel);
  }
}

#ifdef __GLIBC__
// The probe follows glibc's own choice of expm1: a kernel where glibc runs its FMA build, std::tanh where it runs
// its SSE2 build. tests/CMakeLists.txt runs this test a second time with glibc told to ignore FMA and AVX2
// (GLIBC_TUNABLES), and COMPCTL_EXPECT_LIBM_TANH set. A failure without it means glibc's tanh or expm1 changed.
TEST(TanhKernel, FollowsGlibcsChoiceOfExpm1) {
  const bool fma_hidden = std::getenv("COMPCTL_EXPECT_LIBM_TANH") != nullptr;
  const bool fma_here = detail::tanh_kernel_runs(TanhKernel::avx2_fma);
  if (fma_hidden || !fma_here) {
    EXPECT_EQ(detail::matching_tanh_kernel(), TanhKernel::libm);
  } else {
    EXPECT_EQ(detail::matching_tanh_kernel(),
              detail::tanh_kernel_runs(TanhKernel::avx512_fma) ? TanhKernel::avx512_fma : TanhKernel::avx2_fma);
  }
}
#endif

Eigen::VectorXd random_parameters(Eigen::Index n, std::uint64_t seed, double scale) {
  Rng rng(seed);
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = rng.uniform(-scale, scale);
  return v;
}

// respond_batch() gives each network respond()'s bits: any count (full and short batches), inputs, outputs,
// weights small, ordinary and saturating, and a network with a NaN weight among finite ones.
TEST(RecurrentNetwork, RespondBatchEqualsRespondBitForBit) {
  for (const int inputs : {0, 1, 3}) {
    for (const int outputs : {1, 7}) {
      const RecurrentNetwork net({.neurons = 7, .inputs = inputs, .outputs = outputs});
      Eigen::MatrixXd x(inputs, 60);
      for (Eigen::Index t = 0; t < 60; ++t)
        for (int k = 0; k < inputs; ++k) x(k, t) = std::cos(0.1 * static_cast<double>(t * (k + 1)));
      for (const std::size_t count :
           {std::size_t{1}, std::size_t{2}, std::size_t{8}, std::size_t{13}, std::size_t{17}}) {
        std::vector<Eigen::VectorXd> p;
        for (std::size_t c = 0; c < count; ++c)
          p.push_back(random_parameters(net.parameter_count(), 100 + c, c % 3 == 0 ? 0.01 : c % 3 == 1 ? 0.7 : 9.0));
        if (count > 8) p[9][5] = std::numeric_limits<double>::quiet_NaN();
        std::vector<Eigen::MatrixXd> out(count, Eigen::MatrixXd::Constant(outputs, 60, -5.0));
        std::vector<const double*> pp;
        std::vector<double*> op;
        for (std::size_t c = 0; c < count; ++c) {
          pp.push_back(p[c].data());
          op.push_back(out[c].data());
        }
        Eigen::VectorXd state(net.state_size());
        net.respond_batch(pp.data(), count, x, op.data(), state);
        for (std::size_t c = 0; c < count; ++c) {
          Eigen::MatrixXd expected(outputs, 60);
          net.respond(p[c], x, expected, state);
          for (Eigen::Index i = 0; i < expected.size(); ++i)
            ASSERT_EQ(bits(out[c].data()[i]), bits(expected.data()[i]))
                << "inputs " << inputs << ", outputs " << outputs << ", count " << count << ", network " << c
                << ", entry " << i;
        }
      }
    }
  }
}

// Where glibc runs its FMA expm1, every FMA build this CPU runs gives the same bits, not only the chosen one
// (on an AVX-512 machine the AVX2 build is otherwise never run).
TEST(TanhKernel, EveryFmaBuildThisCpuRunsGivesRespondsBits) {
  if (detail::matching_tanh_kernel() == TanhKernel::libm) GTEST_SKIP() << "glibc runs its SSE2 expm1 here";
  const RecurrentNetwork net;
  Eigen::MatrixXd x(1, 100);
  for (Eigen::Index t = 0; t < 100; ++t) x(0, t) = std::cos(0.1256 * static_cast<double>(t));
  std::vector<Eigen::VectorXd> p;
  for (int c = 0; c < detail::kRnnBatch; ++c)
    p.push_back(random_parameters(net.parameter_count(), 40 + c, 0.3 * (c + 1)));
  const std::vector<double> args = tanh_arguments();
  for (TanhKernel kernel : {TanhKernel::avx2_fma, TanhKernel::avx512_fma}) {
    if (!detail::tanh_kernel_runs(kernel)) continue;
    std::vector<double> y = args;
    detail::tanh_block(y.data(), y.size(), kernel);
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (std::isnan(args[i])) continue;
      ASSERT_EQ(bits(y[i]), bits(std::tanh(args[i]))) << static_cast<int>(kernel) << ", " << i;
    }
    std::vector<Eigen::MatrixXd> out(detail::kRnnBatch, Eigen::MatrixXd(1, 100));
    detail::RnnBatch batch;
    batch.inputs_data = x.data();
    batch.steps = 100;
    for (int c = 0; c < detail::kRnnBatch; ++c) {
      batch.parameters[c] = p[static_cast<std::size_t>(c)].data();
      batch.outputs_data[c] = out[static_cast<std::size_t>(c)].data();
    }
    detail::respond7_batch(batch, kernel);
    Eigen::VectorXd state(net.state_size());
    for (int c = 0; c < detail::kRnnBatch; ++c) {
      Eigen::MatrixXd expected(1, 100);
      net.respond(p[static_cast<std::size_t>(c)], x, expected, state);
      for (Eigen::Index t = 0; t < 100; ++t)
        ASSERT_EQ(bits(out[static_cast<std::size_t>(c)](0, t)), bits(expected(0, t)))
            << static_cast<int>(kernel) << ", network " << c << ", t " << t;
    }
  }
  EXPECT_THROW(detail::respond7_batch(detail::RnnBatch{}, TanhKernel::libm), std::logic_error);
}

TEST(RecurrentNetwork, BatchSizeIsEightForThePapersSizeOnly) {
  const std::size_t expected = detail::matching_tanh_kernel() == TanhKernel::libm ? 1 : detail::kRnnBatch;
  EXPECT_EQ(RecurrentNetwork().batch_size(), expected);
  EXPECT_EQ(RecurrentNetwork({.neurons = 8}).batch_size(), 1u);
  EXPECT_EQ(RecurrentNetwork({.neurons = 7, .inputs = detail::kRnnBatchInputs + 1}).batch_size(), 1u);
}

}  // namespace
}  // namespace compctl
