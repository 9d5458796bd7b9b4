#include "detail/rnn_batch.hpp"

#include <bit>
#include <cmath>
#include <compctl/core/rng.hpp>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "rnn_batch_kernel.hpp"

namespace compctl::detail {
namespace {

// Where glibc's two builds of expm1 (FMA and SSE2) give tanh different bits, found by comparing them on random
// arguments: where glibc runs its SSE2 build (a CPU without FMA, or GLIBC_TUNABLES), the kernels fail here.
constexpr double kBuildsDiffer[] = {
    -0x1.fc5d89ee2d41ap-4, -0x1.b1cc8f9d26298p-4, -0x1.800ceb500a3d5p-3, 0x1.d3d1535247e4p-4,
    -0x1.b9769f3f73347p-1, 0x1.21adc8bcc59fcp-1,  -0x1.0483661f234fep-1, -0x1.e965240d862dap-2,
    -0x1.9c8677e48d011p+0, -0x1.90420b43815e8p+0, 0x1.3c1119cf8df54p+0,  -0x1.9edb3e1ecf944p+0,
};

// The probe: the values above, every branch's edges and their neighbours, and 4096 values spread over the
// saturation range and the binades down to 2^-60.
std::vector<double> probe_values() {
  std::vector<double> v(std::begin(kBuildsDiffer), std::end(kBuildsDiffer));
  constexpr double kLn2 = 0.6931471805599453;
  for (double edge : {0x1p-55, 0.5 * kLn2, kLn2, 1.5 * kLn2, 1.0, 2.0, 10.0, 19.5, 22.0, 28.0, 44.0}) {
    for (double x : {edge, std::nextafter(edge, 0.0), std::nextafter(edge, 100.0), edge / 2}) {
      v.push_back(x);
      v.push_back(-x);
    }
  }
  v.push_back(0.0);
  v.push_back(-0.0);
  Rng rng(20261225);
  for (int i = 0; i < 4096; ++i) {
    const double magnitude = i % 2 == 0 ? rng.uniform(0.0, 25.0)
                                        : std::ldexp(rng.uniform(1.0, 2.0), -static_cast<int>(rng.uniform(0.0, 60.0)));
    v.push_back(rng.uniform() < 0.5 ? magnitude : -magnitude);
  }
  return v;
}

bool matches_libm(TanhKernel kernel) {
  std::vector<double> x = probe_values();
  std::vector<double> y = x;
  tanh_block(y.data(), y.size(), kernel);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::bit_cast<std::uint64_t>(y[i]) != std::bit_cast<std::uint64_t>(std::tanh(x[i]))) return false;
  return true;
}

}  // namespace

bool tanh_kernel_runs(TanhKernel kernel) {
  switch (kernel) {
    case TanhKernel::libm:
      return true;
    case TanhKernel::avx2_fma:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case TanhKernel::avx512_fma:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("avx512f");
  }
  return false;
}

TanhKernel matching_tanh_kernel() {
  static const TanhKernel chosen = [] {
    for (TanhKernel k : {TanhKernel::avx512_fma, TanhKernel::avx2_fma})
      if (tanh_kernel_runs(k) && matches_libm(k)) return k;
    return TanhKernel::libm;
  }();
  return chosen;
}

void tanh_block(double* x, std::size_t n, TanhKernel kernel) {
  switch (kernel) {
    case TanhKernel::libm:
      for (std::size_t i = 0; i < n; ++i) x[i] = std::tanh(x[i]);
      return;
    case TanhKernel::avx2_fma:
      return tanh_block_avx2_fma(x, n);
    case TanhKernel::avx512_fma:
      return tanh_block_avx512_fma(x, n);
  }
}

void respond7_batch(const RnnBatch& batch, TanhKernel kernel) {
  switch (kernel) {
    case TanhKernel::libm:
      throw std::logic_error("respond7_batch: std::tanh has no batched kernel (use RecurrentNetwork::respond_batch)");
    case TanhKernel::avx2_fma:
      return respond7_batch_avx2_fma(batch);
    case TanhKernel::avx512_fma:
      return respond7_batch_avx512_fma(batch);
  }
}

}  // namespace compctl::detail
