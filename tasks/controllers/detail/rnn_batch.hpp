#pragma once
/// Responses of 7-neuron recurrent networks (the paper's size) eight at a time, one network per vector lane, with
/// the bits of RecurrentNetwork::respond(): the tanh is glibc's, transcribed for vectors, and used only where it
/// gives the bits of the std::tanh this process calls (docs/function-fitting.md, "Speed of an evaluation").
#include <cstddef>

namespace compctl::detail {

/// Networks per kernel call.
inline constexpr int kRnnBatch = 8;
/// Inputs per network the kernel takes (the paper's networks have one).
inline constexpr int kRnnBatchInputs = 4;

/// One kernel call: kRnnBatch networks of 7 neurons, one input sequence.
struct RnnBatch {
  const double* parameters[kRnnBatch] = {};  ///< each genotype: u (7 x inputs), then v (7 x 7), row-major
  int inputs = 1;                            ///< 0 .. kRnnBatchInputs
  const double* inputs_data = nullptr;       ///< x(t) at inputs_data + t * inputs_stride
  std::ptrdiff_t inputs_stride = 1;
  std::ptrdiff_t steps = 0;
  int outputs = 1;                       ///< the first `outputs` neurons, 1 .. 7
  double* outputs_data[kRnnBatch] = {};  ///< network c's o(t) at outputs_data[c] + t * outputs_stride
  std::ptrdiff_t outputs_stride = 1;
};

/// What computes tanh: std::tanh, or glibc's tanh with the build of expm1 it runs on CPUs with FMA and AVX2,
/// transcribed for vectors. (Its SSE2 build, transcribed for two lanes, was slower than std::tanh.)
enum class TanhKernel {
  libm,        ///< std::tanh itself, when no kernel gives its bits
  avx2_fma,    ///< four lanes
  avx512_fma,  ///< eight lanes
};

/// Whether this CPU runs kernel.
bool tanh_kernel_runs(TanhKernel kernel);
/// The widest kernel this CPU runs whose tanh equals this process's std::tanh on every probe value (decided once);
/// libm when none does (a CPU without FMA, another libm, or glibc told by GLIBC_TUNABLES to pick its SSE2 expm1).
TanhKernel matching_tanh_kernel();
/// x[i] = tanh(x[i]) for i < n, by kernel (which must run here).
void tanh_block(double* x, std::size_t n, TanhKernel kernel);
/// The batch's responses by kernel, which must run here; throws std::logic_error for libm (no kernel).
void respond7_batch(const RnnBatch& batch, TanhKernel kernel);

}  // namespace compctl::detail
