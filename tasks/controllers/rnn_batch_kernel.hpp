#pragma once
// The body of the batched 7-neuron kernel, included by rnn_batch_avx2.cpp and rnn_batch_avx512.cpp: each compiles
// it for its instruction set (flags in tasks/CMakeLists.txt), so everything here has internal linkage. The tanh is
// glibc's (fdlibm's tanh around its expm1, their algorithm and constants: Sun Microsystems' fdlibm, freely
// granted), operation for operation; why and how: docs/function-fitting.md, "Speed of an evaluation".
#include <immintrin.h>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "detail/rnn_batch.hpp"

namespace compctl::detail {

// Each build's two entry points (defined in its file; rnn_batch.cpp picks one).
void tanh_block_avx2_fma(double* x, std::size_t n);
void tanh_block_avx512_fma(double* x, std::size_t n);
void respond7_batch_avx2_fma(const RnnBatch& batch);
void respond7_batch_avx512_fma(const RnnBatch& batch);

// The vector types never cross a function boundary that is not inlined (see rbm_samplers.cpp).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
namespace {

template <int W>
struct Vec {
  typedef double f64 __attribute__((vector_size(8 * W)));
  typedef std::int64_t i64 __attribute__((vector_size(8 * W)));
  typedef std::int32_t i32 __attribute__((vector_size(4 * W)));
};

// x where mask is set (all ones), else y: a blend instruction.
template <typename F, typename I>
[[gnu::always_inline]] inline F select(const I& mask, const F& x, const F& y) {
  return mask ? x : y;
}

template <int W>
[[gnu::always_inline]] inline typename Vec<W>::f64 splat(double v) {
  return typename Vec<W>::f64{} + v;
}

constexpr double from_bits(std::uint64_t bits) { return std::bit_cast<double>(bits); }

// a * b + c rounded once, where glibc's FMA build of expm1 fuses. The code is compiled with -ffp-contract=off, so
// nothing else is fused.
#if defined(__AVX512F__)
[[gnu::always_inline]] inline Vec<8>::f64 mul_add(Vec<8>::f64 a, Vec<8>::f64 b, Vec<8>::f64 c) {
  return _mm512_fmadd_pd(a, b, c);
}
#endif
#if defined(__FMA__)
[[gnu::always_inline]] inline Vec<4>::f64 mul_add(Vec<4>::f64 a, Vec<4>::f64 b, Vec<4>::f64 c) {
  return _mm256_fmadd_pd(a, b, c);
}
#endif

// glibc's expm1 (fdlibm's, with its polynomial in Estrin's form; the build it runs on CPUs with FMA and AVX2) on
// the arguments tanh gives it, [-2, -2^-54] and [2, 44). There it takes four of its branches, by
// k = round(arg / ln 2): k = 0, k = -1, k <= -2 or k > 56, and 2 <= k <= 56 (two forms); all are computed and
// each lane's own is kept.
template <int W>
[[gnu::always_inline]] inline typename Vec<W>::f64 expm1_for_tanh(typename Vec<W>::f64 arg) {
  using f64 = typename Vec<W>::f64;
  using i64 = typename Vec<W>::i64;
  using i32 = typename Vec<W>::i32;
  const f64 one = splat<W>(1.0);
  const f64 half = splat<W>(0.5);
  const f64 ln2_hi = splat<W>(from_bits(0x3fe62e42fee00000));
  const f64 ln2_lo = splat<W>(from_bits(0x3dea39ef35793c76));
  const f64 abs_arg = reinterpret_cast<f64>(reinterpret_cast<i64>(arg) & 0x7fffffffffffffff);
  const i64 negative = arg < 0.0;
  // glibc compares the high word: <= 0x3fd62e42 (0.5 ln 2) takes k = 0, <= 0x3ff0a2b1 (1.5 ln 2) k = +-1.
  const i64 k_zero = abs_arg < from_bits(0x3fd62e4300000000);
  const i64 k_one = abs_arg < from_bits(0x3ff0a2b200000000);
  const f64 shifted = splat<W>(from_bits(0x3ff71547652b82fe)) * arg + select(negative, -half, half);
  f64 kd = __builtin_convertvector(__builtin_convertvector(shifted, i32), f64);  // truncated, as glibc's (int)
  kd = select(k_zero, f64{}, select(k_one, select(negative, -one, one), kd));
  // k as an integer: kd is integral and small, so kd + 1.5 2^52 holds it in its low bits.
  const i64 k = reinterpret_cast<i64>(kd + 0x1.8p52) - reinterpret_cast<i64>(splat<W>(0x1.8p52));
  // hi = arg - k ln2_hi is exact (ln2_hi ends in 32 zero bits), so glibc's fused form of it gives these bits.
  const f64 hi = arg - kd * ln2_hi;
  const f64 lo = kd * ln2_lo;
  const f64 x = hi - lo;
  const f64 c = (hi - x) - lo;
  const f64 hfx = x * half;
  const f64 hxs = x * hfx;
  const f64 h2 = hxs * hxs;
  const f64 h4 = h2 * h2;
  const f64 r1 = mul_add(
      h4, mul_add(hxs, splat<W>(from_bits(0xbe8afdb76e09c32d)), splat<W>(from_bits(0x3ed0cfca86e65239))),
      mul_add(h2, mul_add(hxs, splat<W>(from_bits(0xbf14ce199eaadbb7)), splat<W>(from_bits(0x3f5a01a019fe5585))),
              mul_add(hxs, splat<W>(from_bits(0xbfa11111111110f4)), one)));
  const f64 t = mul_add(-r1, hfx, splat<W>(3.0));
  const f64 e = ((r1 - t) / mul_add(-x, t, splat<W>(6.0))) * hxs;
  const f64 if_k_zero = x - mul_add(e, x, -hxs);
  const f64 ec = mul_add(e - c, x, -c) - hxs;
  const f64 if_k_minus_one = mul_add(x - ec, half, -half);
  // Otherwise y 2^k, k added to y's exponent; 2^-k and 1 - 2^-k are exact, as glibc's bit patterns are.
  const f64 two_to_minus_k = reinterpret_cast<f64>((0x3ff - k) << 52);
  const i64 far = (k <= -2) | (k > 56);
  f64 y = select(k < 20, (one - two_to_minus_k) - (ec - x), (x - (ec + two_to_minus_k)) + one);
  y = select(far, one - (ec - x), y);
  y = reinterpret_cast<f64>(reinterpret_cast<i64>(y) + (k << 52));
  y = select(far, y - one, y);
  return select(k_zero, if_k_zero, select(k == -1, if_k_minus_one, y));
}

// glibc's tanh of each lane (fdlibm's: from expm1(-2|v|) below 1, expm1(2|v|) from 1 to 22, 1 above, v (1 + v)
// below 2^-55), for finite v.
template <int W>
[[gnu::always_inline]] inline typename Vec<W>::f64 tanh_of_finite(typename Vec<W>::f64 v) {
  using f64 = typename Vec<W>::f64;
  using i64 = typename Vec<W>::i64;
  const i64 sign = reinterpret_cast<i64>(v) & static_cast<std::int64_t>(0x8000000000000000ULL);
  const f64 abs_v = reinterpret_cast<f64>(reinterpret_cast<i64>(v) ^ sign);
  const f64 one = splat<W>(1.0), two = splat<W>(2.0);
  const i64 tiny = abs_v < 0x1p-55;
  const i64 saturated = abs_v >= 22.0;
  const i64 below_one = abs_v < 1.0;
  const f64 a = select(tiny | saturated, one, abs_v);  // keeps the discarded lanes in expm1's domain
  const f64 t = expm1_for_tanh<W>(select(below_one, a * -2.0, a + a));
  const f64 q = select(below_one, -t, two) / (t + two);
  f64 z = select(saturated, one, select(below_one, q, one - q));
  z = reinterpret_cast<f64>(reinterpret_cast<i64>(z) ^ sign);
  return select(tiny, (one + v) * v, z);
}

// Whether v has an infinite or NaN lane (weights out of any search space): those vectors go to libm.
template <int W>
[[gnu::always_inline]] inline typename Vec<W>::i64 non_finite(typename Vec<W>::f64 v) {
  return (reinterpret_cast<typename Vec<W>::i64>(v) & 0x7ff0000000000000) == 0x7ff0000000000000;
}

// Whether any lane of a mask is set.
#if defined(__AVX__)
[[gnu::always_inline]] inline bool any(Vec<4>::i64 m) { return _mm256_movemask_pd(reinterpret_cast<__m256d>(m)) != 0; }
#endif
#if defined(__AVX512F__)
[[gnu::always_inline]] inline bool any(Vec<8>::i64 m) {
  return _mm512_test_epi64_mask(reinterpret_cast<__m512i>(m), reinterpret_cast<__m512i>(m)) != 0;
}
#endif

template <int W>
[[gnu::always_inline]] inline typename Vec<W>::f64 tanh_lanes(typename Vec<W>::f64 v) {
  if (!any(non_finite<W>(v))) [[likely]]
    return tanh_of_finite<W>(v);
  for (int l = 0; l < W; ++l) v[l] = std::tanh(v[l]);
  return v;
}

template <int W>
void tanh_block(double* x, std::size_t n) {
  using f64 = typename Vec<W>::f64;
  std::size_t i = 0;
  for (; i + W <= n; i += W) {
    f64 v;
    std::memcpy(&v, x + i, sizeof v);
    v = tanh_lanes<W>(v);
    std::memcpy(x + i, &v, sizeof v);
  }
  if (i == n) return;
  f64 v{};
  std::memcpy(&v, x + i, (n - i) * sizeof(double));
  v = tanh_lanes<W>(v);
  std::memcpy(x + i, &v, (n - i) * sizeof(double));
}

// kRnnBatch networks of 7 neurons, network c in lane c % W of vector group c / W. Every lane does
// respond_fixed<7>'s arithmetic in its order (recurrent_network.cpp), so each network's outputs are its bits.
template <int W>
void respond7_batch(const RnnBatch& b) {
  using f64 = typename Vec<W>::f64;
  constexpr int N = 7, G = kRnnBatch / W;
  f64 v[N][N][G];                // v[j][i]: weight of neuron j's last output in neuron i's sum
  f64 u[N][kRnnBatchInputs][G];  // u[i][k]: weight of input k in neuron i's sum
  for (int c = 0; c < kRnnBatch; ++c) {
    const double* p = b.parameters[c];
    for (int i = 0; i < N; ++i) {
      for (int k = 0; k < b.inputs; ++k) u[i][k][c / W][c % W] = p[i * b.inputs + k];
      for (int j = 0; j < N; ++j) v[j][i][c / W][c % W] = p[N * b.inputs + i * N + j];
    }
  }
  f64 prev[N][G] = {};
  for (std::ptrdiff_t t = 0; t < b.steps; ++t) {
    const double* xt = b.inputs_data + t * b.inputs_stride;
    f64 a[N][G] = {};
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i)
        for (int g = 0; g < G; ++g) a[i][g] += v[j][i][g] * prev[j][g];
    for (int k = 0; k < b.inputs; ++k) {
      const f64 xk = splat<W>(xt[k]);
      for (int i = 0; i < N; ++i)
        for (int g = 0; g < G; ++g) a[i][g] += u[i][k][g] * xk;
    }
    typename Vec<W>::i64 bad = {};  // one test for all neurons
    for (int i = 0; i < N; ++i)
      for (int g = 0; g < G; ++g) bad |= non_finite<W>(a[i][g]);
    const bool all_finite = !any(bad);
    for (int i = 0; i < N; ++i)
      for (int g = 0; g < G; ++g) prev[i][g] = all_finite ? tanh_of_finite<W>(a[i][g]) : tanh_lanes<W>(a[i][g]);
    for (int c = 0; c < kRnnBatch; ++c)
      for (int m = 0; m < b.outputs; ++m) b.outputs_data[c][t * b.outputs_stride + m] = prev[m][c / W][c % W];
  }
}

}  // namespace
#pragma GCC diagnostic pop
}  // namespace compctl::detail
