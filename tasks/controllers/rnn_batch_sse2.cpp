// The sse2 build of the batched 7-neuron kernel (flags in tasks/CMakeLists.txt).
#include "rnn_batch_kernel.hpp"

namespace compctl::detail {

void tanh_block_sse2(double* x, std::size_t n) { tanh_block<2, false>(x, n); }
void respond7_batch_sse2(const RnnBatch& batch) { respond7_batch<2, false>(batch); }

}  // namespace compctl::detail
