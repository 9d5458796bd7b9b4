// The avx512_fma build of the batched 7-neuron kernel (flags in tasks/CMakeLists.txt).
#include "rnn_batch_kernel.hpp"

namespace compctl::detail {

void tanh_block_avx512_fma(double* x, std::size_t n) { tanh_block<8>(x, n); }
void respond7_batch_avx512_fma(const RnnBatch& batch) { respond7_batch<8>(batch); }

}  // namespace compctl::detail
