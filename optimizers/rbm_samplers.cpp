#include "detail/rbm_samplers.hpp"

#include <immintrin.h>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <type_traits>

// The vector types below never cross a function boundary that is not inlined, so the compilers' warning that
// passing them by value would change the ABI without AVX does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace compctl::detail {
namespace {

// GCC's vector extensions (clang has them too): each operation is elementwise IEEE arithmetic, so every build
// computes the same bits. We compile with -ffp-contract=off, so no build fuses a multiply and an add.
typedef std::uint64_t u64x4 __attribute__((vector_size(32)));

// The instruction sets of the two fast builds, as GCC's and clang's target attribute names them.
#define COMPCTL_AVX2 gnu::target("avx2")
#define COMPCTL_AVX512 gnu::target("avx2,avx512f,avx512vl,avx512dq,avx512bw")

template <typename Kernel>
Kernel pick(SamplerBuild build, Kernel portable, Kernel avx2, Kernel avx512) {
  return build == SamplerBuild::avx512 ? avx512 : build == SamplerBuild::avx2 ? avx2 : portable;
}

// Words are drawn in chunks of this many (one call of the word source per chunk).
constexpr std::size_t kWordChunk = 256;

// ---- vectors of W floats (and their masks), for the Bernoulli draws and the float Box-Muller ----
//
// W = 4 in the portable build, 8 in the AVX2 one and 16 in the AVX-512 one: each build's register width, whose
// comparisons and conversions it has as instructions (GCC does wider ones element by element). The operations
// are the same whatever W.

template <int W>
struct Simd {
  typedef float f32 __attribute__((vector_size(4 * W)));
  typedef std::int32_t i32 __attribute__((vector_size(4 * W)));
  typedef std::uint32_t u32 __attribute__((vector_size(4 * W)));
  typedef double f64 __attribute__((vector_size(8 * W)));
};

// The bits of x where mask is set, else those of y.
template <typename F, typename I>
[[gnu::always_inline]] inline F select(const I& mask, const F& x, const F& y) {
  return reinterpret_cast<F>((mask & reinterpret_cast<I>(x)) | (~mask & reinterpret_cast<I>(y)));
}

// ---- words: eight xoshiro256** lanes, two vectors of four ----

struct Lanes {
  u64x4 s0[2], s1[2], s2[2], s3[2];
};

[[gnu::always_inline]] inline u64x4 rotl(const u64x4& x, int k) { return (x << k) | (x >> (64 - k)); }

// rows rows of eight words: word 8 r + k is lane k's r-th output. x * 5 and x * 9 as shifts and adds: SSE2 and
// AVX2 have no 64-bit multiply, and the products are the same.
[[gnu::always_inline]] inline void step_lanes(Lanes& l, std::uint64_t* out, std::size_t rows) {
  Lanes s = l;  // in registers for the loop
  for (std::size_t r = 0; r < rows; ++r)
    for (int half = 0; half < 2; ++half) {
      const u64x4 scrambled = rotl(s.s1[half] + (s.s1[half] << 2), 7);
      const u64x4 result = scrambled + (scrambled << 3);
      std::memcpy(out + 8 * r + 4 * half, &result, sizeof result);
      const u64x4 t = s.s1[half] << 17;
      s.s2[half] ^= s.s0[half];
      s.s3[half] ^= s.s1[half];
      s.s1[half] ^= s.s2[half];
      s.s0[half] ^= s.s3[half];
      s.s2[half] ^= t;
      s.s3[half] = rotl(s.s3[half], 45);
    }
  l = s;
}
void step_lanes_portable(Lanes& l, std::uint64_t* out, std::size_t rows) { step_lanes(l, out, rows); }
[[COMPCTL_AVX2]] void step_lanes_avx2(Lanes& l, std::uint64_t* out, std::size_t rows) { step_lanes(l, out, rows); }
[[COMPCTL_AVX512]] void step_lanes_avx512(Lanes& l, std::uint64_t* out, std::size_t rows) { step_lanes(l, out, rows); }

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The words of one sampling call: from eight lanes when the call needs at least kLaneMinimumWords, else from
// rng. The lanes' 32 state words are splitmix64 of one word of rng, lane by lane.
class CallWords {
 public:
  CallWords(Rng& rng, std::size_t total, SamplerBuild build)
      : rng_(rng), use_lanes_(total >= kLaneMinimumWords), build_(build) {
    if (!use_lanes_) return;
    std::uint64_t x = rng.next();
    for (int k = 0; k < 8; ++k)
      for (u64x4* word : {lanes_.s0, lanes_.s1, lanes_.s2, lanes_.s3}) word[k / 4][k % 4] = splitmix64(x);
  }

  // The next n words; a count that is not a multiple of 8 ends the call (the rest of its row is dropped).
  void fill(std::uint64_t* out, std::size_t n) {
    if (!use_lanes_) return rng_.fill(out, n);
    const auto step = pick(build_, step_lanes_portable, step_lanes_avx2, step_lanes_avx512);
    step(lanes_, out, n / 8);
    if (n % 8 != 0) {
      std::uint64_t row[8];
      step(lanes_, row, 1);
      std::copy(row, row + n % 8, out + n / 8 * 8);
    }
  }

 private:
  Rng& rng_;
  bool use_lanes_;
  SamplerBuild build_;
  Lanes lanes_;  // set only when used: zeroing it cost a tenth of a small call
};

// ---- the double ziggurat: 1024 layers (Marsaglia and Tsang, in Doornik's form) ----
//
// The fast path (about 99.6 % of draws) is a table lookup, a product and a comparison for every word of a chunk,
// with no branch, so that it runs four words at a time. The draws it rejects are then redone one by one by the
// slow path, with words from rng itself. More layers reject fewer draws (128: 2.8 %, 1024: 0.43 %); the table
// (16 KiB) still fits the L1 cache.

struct ZigguratTables {
  static constexpr int kLayers = 1024;
  static constexpr double kR = 4.038849846109504;      // start of the tail
  static constexpr double kV = 1.2263246463530893e-3;  // area of each layer
  std::array<double, kLayers + 1> x{};
  std::array<double, kLayers + 1> f{};  // exp(-x^2 / 2)
  ZigguratTables() {
    double fx = std::exp(-0.5 * kR * kR);
    x[0] = kV / fx;
    x[1] = kR;
    x[kLayers] = 0.0;
    for (int i = 2; i < kLayers; ++i) {
      x[i] = std::sqrt(-2.0 * std::log(kV / x[i - 1] + fx));
      fx = std::exp(-0.5 * x[i] * x[i]);
    }
    for (int i = 0; i <= kLayers; ++i) f[i] = std::exp(-0.5 * x[i] * x[i]);
  }
};

const ZigguratTables& ziggurat_tables() {
  static const ZigguratTables tables;
  return tables;
}

// A word's layer (its low 10 bits) and signed uniform in [-1, 1) (its top 52 bits, exactly: 2 y - 3 for y in
// [1, 2) built from the bits), which share no bits.
inline std::uint64_t layer_of(std::uint64_t word) { return word & (ZigguratTables::kLayers - 1); }
inline double signed_uniform(std::uint64_t word) {
  return 2.0 * std::bit_cast<double>((word >> 12) | 0x3FF0000000000000ULL) - 3.0;
}

// Uniform in (0, 1): never 0, so its log is finite.
inline double open_uniform(Rng& rng) { return (static_cast<double>(rng.next() >> 11) + 0.5) * 0x1.0p-53; }

double normal_tail(Rng& rng, bool negative) {
  double x, y;
  do {
    x = std::log(open_uniform(rng)) / ZigguratTables::kR;
    y = std::log(open_uniform(rng));
  } while (-2.0 * y < x * x);
  return negative ? x - ZigguratTables::kR : ZigguratTables::kR - x;
}

// The slow path for a rejected word of layer i and signed uniform u: the base layer's tail, the wedge test
// (one exp), and on rejection fresh tries, all with words from rng.
double ziggurat_slow(Rng& rng, const ZigguratTables& t, std::uint64_t i, double u) {
  while (true) {
    if (i == 0) return normal_tail(rng, u < 0.0);
    const double x = u * t.x[i];
    if (t.f[i] + rng.uniform() * (t.f[i + 1] - t.f[i]) < std::exp(-0.5 * x * x)) return x;
    const std::uint64_t word = rng.next();
    i = layer_of(word);
    u = signed_uniform(word);
    if (std::fabs(u * t.x[i]) < t.x[i + 1]) return u * t.x[i];
  }
}

// The fast path over words [from, to): out[j] = u x[i], and bit j % 64 of rejected[j / 64] set where
// |u x[i]| >= x[i + 1]. rejected starts zeroed.
void ziggurat_fast_portable(const ZigguratTables& t, const std::uint64_t* words, double* out, std::uint64_t* rejected,
                            std::size_t from, std::size_t to) {
  for (std::size_t j = from; j < to; ++j) {
    const std::uint64_t i = layer_of(words[j]);
    const double x = signed_uniform(words[j]) * t.x[i];
    out[j] = x;
    rejected[j / 64] |= static_cast<std::uint64_t>(!(std::fabs(x) < t.x[i + 1])) << (j % 64);
  }
}
// The same, four words at a time: the same operations on the same values, so the same bits. Each word's
// x[i] and x[i + 1] come in one 16-byte load (AVX2's gathers measured slower than these loads and shuffles).
[[COMPCTL_AVX2, gnu::always_inline]] inline void ziggurat_fast_vector(const ZigguratTables& t,
                                                                      const std::uint64_t* words, double* out,
                                                                      std::uint64_t* rejected, std::size_t from,
                                                                      std::size_t to) {
  const __m256i one_bits = _mm256_set1_epi64x(0x3FF0000000000000LL);
  const __m256d two = _mm256_set1_pd(2.0), three = _mm256_set1_pd(3.0), sign = _mm256_set1_pd(-0.0);
  auto pair = [&](std::size_t j) { return _mm_loadu_pd(t.x.data() + layer_of(words[j])); };  // x[i], x[i + 1]
  std::size_t j = from;
  for (; j + 4 <= to; j += 4) {
    const __m256i w = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(words + j));
    const __m256d y = _mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64(w, 12), one_bits));
    const __m256d u = _mm256_sub_pd(_mm256_mul_pd(two, y), three);
    const __m256d pairs02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(pair(j)), pair(j + 2), 1);
    const __m256d pairs13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(pair(j + 1)), pair(j + 3), 1);
    const __m256d x = _mm256_mul_pd(u, _mm256_unpacklo_pd(pairs02, pairs13));
    _mm256_storeu_pd(out + j, x);
    const __m256d bound = _mm256_unpackhi_pd(pairs02, pairs13);
    const int bad = _mm256_movemask_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, x), bound, _CMP_NLT_UQ));
    rejected[j / 64] |= static_cast<std::uint64_t>(bad) << (j % 64);
  }
  ziggurat_fast_portable(t, words, out, rejected, j, to);
}
[[COMPCTL_AVX2]] void ziggurat_fast_avx2(const ZigguratTables& t, const std::uint64_t* words, double* out,
                                         std::uint64_t* rejected, std::size_t from, std::size_t to) {
  ziggurat_fast_vector(t, words, out, rejected, from, to);
}
[[COMPCTL_AVX512]] void ziggurat_fast_avx512(const ZigguratTables& t, const std::uint64_t* words, double* out,
                                             std::uint64_t* rejected, std::size_t from, std::size_t to) {
  ziggurat_fast_vector(t, words, out, rejected, from, to);
}

// ---- Bernoulli draws in single precision for both storage types, W at a time ----

// exp(x) for x in [-87, 88] (relative error about 2e-7): Cody-Waite reduction by ln 2 and Cephes' expf
// polynomial; 2^k from the bits of t (bits(t) = bits(kShift) + k).
template <typename F, typename I>
[[gnu::always_inline]] inline F exp_approx(const F& x) {
  constexpr float kShift = 12582912.0f;  // 1.5 * 2^23: adding it rounds to an integer held in the low bits
  const F t = x * 1.44269504088896341f + kShift;
  const F k = t - kShift;
  const F r = (x - k * 0.693359375f) - k * -2.12194440e-4f;  // ln 2 = 0.693359375 - 2.12194440e-4
  // The polynomial by Estrin's scheme: half of Horner's dependency chain.
  const F r2 = r * r;
  const F p01 = r * 1.6666665459e-1f + 5.0000001201e-1f;
  const F p23 = r * 8.3334519073e-3f + 4.1665795894e-2f;
  const F p45 = r * 1.9875691500e-4f + 1.3981999507e-3f;
  const F p = ((p45 * r2 + p23) * r2 + p01) * r2 + r + 1.0f;
  const I bits = (reinterpret_cast<I>(t) - std::bit_cast<std::int32_t>(kShift) + 127) << 23;
  return p * reinterpret_cast<F>(bits);
}

// W draws, from pre-activations in to h in out (which may be in): draw k takes the 32-bit half k of the words
// (halves[k], low half of each word first), u = (top 23 bits + 0.5) 2^-23. -a is clamped into [-87, 88]:
// exp(-a) = e^88 gives h = 0 but for u < 6e-39, e^-87 gives h = 1; a NaN stays NaN (both comparisons false) and
// gives h = 0.
template <int W, typename Scalar>
[[gnu::always_inline]] inline void bernoulli_draws(const Scalar* in, Scalar* out, const std::uint32_t* halves) {
  using F = typename Simd<W>::f32;
  using I = typename Simd<W>::i32;
  using D = typename Simd<W>::f64;
  F x;
  if constexpr (std::is_same_v<Scalar, double>) {
    D wide;
    std::memcpy(&wide, in, sizeof wide);
    x = __builtin_convertvector(wide, F);
  } else {
    std::memcpy(&x, in, sizeof x);
  }
  x = -x;
  x = select(x < -87.0f, F{} - 87.0f, x);
  x = select(x > 88.0f, F{} + 88.0f, x);
  const F e = exp_approx<F, I>(x);
  typename Simd<W>::u32 bits;
  std::memcpy(&bits, halves, sizeof bits);
  const F u = (__builtin_convertvector(reinterpret_cast<I>(bits >> 9), F) + 0.5f) * 0x1.0p-23f;
  const I below = u * (1.0f + e) < 1.0f;
  const F h = reinterpret_cast<F>(below & std::bit_cast<std::int32_t>(1.0f));
  if constexpr (std::is_same_v<Scalar, double>) {
    const D wide = __builtin_convertvector(h, D);
    std::memcpy(out, &wide, sizeof wide);
  } else {
    std::memcpy(out, &h, sizeof h);
  }
}

// groups groups of eight draws, W at a time.
template <int W, typename Scalar>
[[gnu::always_inline]] inline void bernoulli_groups(const Scalar* in, Scalar* out, const std::uint32_t* halves,
                                                    std::size_t groups) {
  const std::size_t n = 8 * groups;
  std::size_t k = 0;
  for (; k + W <= n; k += W) bernoulli_draws<W>(in + k, out + k, halves + k);
  if constexpr (W == 16)
    if (k < n) bernoulli_draws<8>(in + k, out + k, halves + k);
}
template <typename Scalar>
void bernoulli_groups_portable(const Scalar* in, Scalar* out, const std::uint32_t* halves, std::size_t groups) {
  bernoulli_groups<4>(in, out, halves, groups);
}
template <typename Scalar>
[[COMPCTL_AVX2]] void bernoulli_groups_avx2(const Scalar* in, Scalar* out, const std::uint32_t* halves,
                                            std::size_t groups) {
  bernoulli_groups<8>(in, out, halves, groups);
}
template <typename Scalar>
[[COMPCTL_AVX512]] void bernoulli_groups_avx512(const Scalar* in, Scalar* out, const std::uint32_t* halves,
                                                std::size_t groups) {
  bernoulli_groups<16>(in, out, halves, groups);
}

template <typename Scalar>
void bernoulli(Scalar* a, std::size_t n, Rng& rng, SamplerBuild build) {
  const auto groups_of =
      pick(build, bernoulli_groups_portable<Scalar>, bernoulli_groups_avx2<Scalar>, bernoulli_groups_avx512<Scalar>);
  constexpr std::size_t kChunk = 2 * kWordChunk;  // draws per chunk
  CallWords words(rng, 4 * ((n + 7) / 8), build);
  std::array<std::uint64_t, kWordChunk> chunk;
  const auto* halves = reinterpret_cast<const std::uint32_t*>(chunk.data());  // x86-64: low half first
  for (std::size_t start = 0; start < n; start += kChunk) {
    const std::size_t m = std::min(kChunk, n - start), full = m / 8 * 8, rest = m % 8;
    Scalar* chunk_a = a + start;
    words.fill(chunk.data(), 4 * ((m + 7) / 8));
    if (rest == 0) {
      groups_of(chunk_a, chunk_a, halves, m / 8);
      continue;
    }
    // The last draws by the same kernel, as the group that ends at the chunk's end, computed first (into last,
    // from inputs no store has touched yet) and its first 8 - rest draws discarded; a chunk of fewer than 8 is
    // padded. Copying the rest into a padded group made a wide load right after narrow stores, a stall that
    // cost more than the draws themselves at B = 1.
    Scalar last[8] = {};
    if (m >= 8) {
      groups_of(chunk_a + m - 8, last, halves + m - 8, 1);
      groups_of(chunk_a, chunk_a, halves, m / 8);
      std::copy(last + 8 - rest, last + 8, chunk_a + full);
    } else {
      std::copy(chunk_a, chunk_a + m, last);
      groups_of(last, last, halves, 1);
      std::copy(last, last + m, chunk_a);
    }
  }
}

// ---- the float Box-Muller, W words at a time ----
//
// Uniforms are 23-bit (u = (x + 0.5) 2^-23, exact in float, never 0 or 1). The operations are those of the SSE2
// kernel it replaced (commit 9ea10f5's), in the same order, so the float RBM's normals kept their bits.

// W uniforms in (0, 1) from the top 23 bits of W 32-bit values.
template <int W>
[[gnu::always_inline]] inline typename Simd<W>::f32 open_uniform(const typename Simd<W>::u32& bits) {
  using F = typename Simd<W>::f32;
  return (__builtin_convertvector(reinterpret_cast<typename Simd<W>::i32>(bits >> 9), F) + 0.5f) * 0x1.0p-23f;
}

// Natural log of W positive normal floats: Cephes' logf (relative error about 1e-7), as in sse_mathfun.
template <int W>
[[gnu::always_inline]] inline typename Simd<W>::f32 log_approx(const typename Simd<W>::f32& in) {
  using F = typename Simd<W>::f32;
  using I = typename Simd<W>::i32;
  const I bits = reinterpret_cast<I>(in);
  F e = __builtin_convertvector((bits >> 23) - 127, F) + 1.0f;
  // The mantissa in [0.5, 1), then moved to [sqrt(1/2) - 1, sqrt(2) - 1) with e adjusted.
  F x = reinterpret_cast<F>((bits & 0x007FFFFF) | std::bit_cast<std::int32_t>(0.5f));
  const I small = x < 0.707106781186547524f;
  x = (x - 1.0f) + reinterpret_cast<F>(reinterpret_cast<I>(x) & small);
  e = e - reinterpret_cast<F>(small & std::bit_cast<std::int32_t>(1.0f));
  const F z = x * x;
  // The degree-8 polynomial by Estrin's scheme: a third of Horner's dependency chain.
  const F p01 = 7.0376836292e-2f * x + -1.1514610310e-1f;
  const F p23 = 1.1676998740e-1f * x + -1.2420140846e-1f;
  const F p45 = 1.4249322787e-1f * x + -1.6668057665e-1f;
  const F p67 = 2.0000714765e-1f * x + -2.4999993993e-1f;
  const F p0_7 = (p01 * z + p23) * (z * z) + (p45 * z + p67);
  F y = p0_7 * x + 3.3333331174e-1f;
  y = (y * x) * z;
  y = y + e * -2.12194440e-4f;
  y = y - z * 0.5f;
  return (x + y) + e * 0.693359375f;
}

// Elementwise sqrt; the file is compiled with -fno-math-errno, so this is one instruction per vector.
template <int W>
[[gnu::always_inline]] inline typename Simd<W>::f32 sqrt_lanes(const typename Simd<W>::f32& in) {
  typename Simd<W>::f32 x = in;
  for (int k = 0; k < W; ++k) x[k] = std::sqrt(x[k]);
  return x;
}

// 2W standard normals from W words: Box-Muller, radius sqrt(-2 log u1) from each word's high half, angle
// pi (u2 - 1/2) in (-pi/2, pi/2) from its low half, turned by pi (both normals negated) when bit 8 of the low
// half is set. sin and cos by their Taylor series to x^11 and x^12 (truncation below 6e-8 on the range). Each
// four words give eight normals: r cos of the four, then r sin.
template <int W>
[[gnu::always_inline]] inline void box_muller(const std::uint64_t* words, float* out) {
  using F = typename Simd<W>::f32;
  using I = typename Simd<W>::i32;
  using U = typename Simd<W>::u32;
  U halves[2];  // the W words as 2W 32-bit halves, low half first
  std::memcpy(halves, words, sizeof halves);
  U high, low;
  for (int k = 0; k < W; ++k) {
    const int i = 2 * k;
    low[k] = halves[i / W][i % W];
    high[k] = halves[(i + 1) / W][(i + 1) % W];
  }
  const F r = sqrt_lanes<W>(-2.0f * log_approx<W>(open_uniform<W>(high)));
  const F x = (open_uniform<W>(low) - 0.5f) * 3.14159265358979f;
  // Both series as polynomials in x^2 by Estrin's scheme.
  const F x2 = x * x, x4 = x2 * x2;
  const F s01 = -2.5052108385e-8f * x2 + 2.7557319224e-6f;
  const F s23 = -1.9841269841e-4f * x2 + 8.3333333333e-3f;
  const F sp = (s01 * x2 + s23) * x2 + -1.6666666667e-1f;
  const F s = x + (x * x2) * sp;
  const F c01 = 2.0876756988e-9f * x2 + -2.7557319224e-7f;
  const F c23 = 2.4801587302e-5f * x2 + -1.3888888889e-3f;
  const F c45 = 4.1666666667e-2f * x2 + -0.5f;
  const F cp = (c01 * x4 + c23) * x4 + c45;
  const F c = 1.0f + x2 * cp;
  const I sign = reinterpret_cast<I>((low >> 8) << 31);
  const F r_cos = reinterpret_cast<F>(reinterpret_cast<I>(r * c) ^ sign);
  const F r_sin = reinterpret_cast<F>(reinterpret_cast<I>(r * s) ^ sign);
  for (int k = 0; k < W; k += 4) {
    std::memcpy(out + 2 * k, reinterpret_cast<const float*>(&r_cos) + k, 4 * sizeof(float));
    std::memcpy(out + 2 * k + 4, reinterpret_cast<const float*>(&r_sin) + k, 4 * sizeof(float));
  }
}

// groups groups of eight normals, each from four words, W words at a time.
template <int W>
[[gnu::always_inline]] inline void box_muller_groups(const std::uint64_t* words, float* out, std::size_t groups) {
  std::size_t g = 0;
  for (; g + W / 4 <= groups; g += W / 4) box_muller<W>(words + 4 * g, out + 8 * g);
  if constexpr (W > 4)
    for (; g < groups; ++g) box_muller<4>(words + 4 * g, out + 8 * g);
}
void box_muller_groups_portable(const std::uint64_t* words, float* out, std::size_t groups) {
  box_muller_groups<4>(words, out, groups);
}
[[COMPCTL_AVX2]] void box_muller_groups_avx2(const std::uint64_t* words, float* out, std::size_t groups) {
  box_muller_groups<8>(words, out, groups);
}
[[COMPCTL_AVX512]] void box_muller_groups_avx512(const std::uint64_t* words, float* out, std::size_t groups) {
  box_muller_groups<16>(words, out, groups);
}

}  // namespace

bool sampler_build_runs(SamplerBuild build) {
  switch (build) {
    case SamplerBuild::portable:
      return true;
    case SamplerBuild::avx2:
      return __builtin_cpu_supports("avx2");
    case SamplerBuild::avx512:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512bw");
  }
  return false;
}

SamplerBuild fastest_sampler_build() {
  static const SamplerBuild build = sampler_build_runs(SamplerBuild::avx512) ? SamplerBuild::avx512
                                    : sampler_build_runs(SamplerBuild::avx2) ? SamplerBuild::avx2
                                                                             : SamplerBuild::portable;
  return build;
}

void standard_normals(Rng& rng, double* out, std::size_t n, SamplerBuild build) {
  const ZigguratTables& t = ziggurat_tables();
  const auto fast = pick(build, ziggurat_fast_portable, ziggurat_fast_avx2, ziggurat_fast_avx512);
  CallWords words(rng, n, build);
  std::array<std::uint64_t, kWordChunk> chunk;
  for (std::size_t start = 0; start < n; start += kWordChunk) {
    const std::size_t m = std::min(kWordChunk, n - start);
    words.fill(chunk.data(), m);
    std::array<std::uint64_t, kWordChunk / 64> rejected{};
    fast(t, chunk.data(), out + start, rejected.data(), 0, m);
    // The rejected draws (rare: about one in 230), in order.
    for (std::size_t block = 0; block < rejected.size(); ++block)
      for (std::uint64_t bits = rejected[block]; bits != 0; bits &= bits - 1) {
        const std::size_t j = 64 * block + static_cast<std::size_t>(std::countr_zero(bits));
        out[start + j] = ziggurat_slow(rng, t, layer_of(chunk[j]), signed_uniform(chunk[j]));
      }
  }
}

void standard_normals(Rng& rng, float* out, std::size_t n, SamplerBuild build) {
  const auto groups_of = pick(build, box_muller_groups_portable, box_muller_groups_avx2, box_muller_groups_avx512);
  constexpr std::size_t kGroups = kWordChunk / 4;
  const std::size_t all_groups = (n + 7) / 8;
  CallWords words(rng, 4 * all_groups, build);
  std::array<std::uint64_t, kWordChunk> chunk;
  for (std::size_t start = 0; start < n; start += 8 * kGroups) {
    const std::size_t m = std::min(8 * kGroups, n - start);
    const std::size_t groups = (m + 7) / 8;
    words.fill(chunk.data(), 4 * groups);
    groups_of(chunk.data(), out + start, m / 8);
    if (m % 8 != 0) {
      float last[8];
      groups_of(chunk.data() + 4 * (groups - 1), last, 1);
      std::copy(last, last + m % 8, out + start + 8 * (groups - 1));
    }
  }
}

void bernoulli_from_preactivation(double* a, std::size_t n, Rng& rng, SamplerBuild build) {
  bernoulli(a, n, rng, build);
}
void bernoulli_from_preactivation(float* a, std::size_t n, Rng& rng, SamplerBuild build) {
  bernoulli(a, n, rng, build);
}

}  // namespace compctl::detail
