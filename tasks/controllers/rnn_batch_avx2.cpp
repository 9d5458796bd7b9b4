// The avx2_fma build of the batched 7-neuron kernel (flags in tasks/CMakeLists.txt).
#include "rnn_batch_kernel.hpp"

namespace compctl::detail {

void tanh_block_avx2_fma(double* x, std::size_t n) { tanh_block<4>(x, n); }
void respond7_batch_avx2_fma(const RnnBatch& batch) { respond7_batch<4>(batch); }

}  // namespace compctl::detail
