#include "gaussian_bernoulli_rbm.hpp"

#include "detail/state_checks.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <compctl/core/fields.hpp>

namespace compctl {
namespace {

constexpr const char* kOwner = "gaussian-bernoulli-rbm";

// ---- fast samplers on Rng's raw words ----

// Ziggurat tables for the standard normal, 128 layers (Doornik 2005, "An improved ziggurat method").
struct ZigguratTables {
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;       // start of the tail
  static constexpr double kV = 9.91256303526217e-3;  // area of each layer
  std::array<double, kLayers + 1> x{};
  std::array<double, kLayers> ratio{};  // x[i + 1] / x[i]
  ZigguratTables() {
    double f = std::exp(-0.5 * kR * kR);
    x[0] = kV / f;
    x[1] = kR;
    x[kLayers] = 0.0;
    for (int i = 2; i < kLayers; ++i) {
      x[i] = std::sqrt(-2.0 * std::log(kV / x[i - 1] + f));
      f = std::exp(-0.5 * x[i] * x[i]);
    }
    for (int i = 0; i < kLayers; ++i) ratio[i] = x[i + 1] / x[i];
  }
};

const ZigguratTables& ziggurat_tables() {
  static const ZigguratTables tables;
  return tables;
}

// Words are drawn in chunks through Rng::fill (one call per chunk, not one per word).
constexpr std::size_t kWordChunk = 256;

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

// The ziggurat's slow path (about 1.2% of draws) for the word that gave layer i and signed uniform u: the
// base layer's tail, the wedge test, and on rejection fresh tries, all with words straight from rng.
double ziggurat_slow(Rng& rng, const ZigguratTables& t, int i, double u) {
  while (true) {
    if (i == 0) return normal_tail(rng, u < 0.0);
    const double x = u * t.x[i];
    const double f0 = std::exp(-0.5 * (t.x[i] * t.x[i] - x * x));
    const double f1 = std::exp(-0.5 * (t.x[i + 1] * t.x[i + 1] - x * x));
    if (f1 + rng.uniform() * (f0 - f1) < 1.0) return x;
    const std::uint64_t word = rng.next();
    i = static_cast<int>(word & 0x7F);
    u = static_cast<double>(word >> 11) * 0x1.0p-52 - 1.0;
    if (std::fabs(u) < t.ratio[i]) return u * t.x[i];
  }
}

// n standard normals into out. The fast path takes one word per normal from a chunk: its layer from the low 7
// bits, its signed uniform from the top 53, so the two never share bits.
void standard_normals(Rng& rng, double* out, std::size_t n) {
  const ZigguratTables& t = ziggurat_tables();
  std::array<std::uint64_t, kWordChunk> words;
  for (std::size_t start = 0; start < n; start += kWordChunk) {
    const std::size_t m = std::min(kWordChunk, n - start);
    rng.fill(words.data(), m);
    for (std::size_t j = 0; j < m; ++j) {
      const std::uint64_t word = words[j];
      const int i = static_cast<int>(word & 0x7F);
      const double u = static_cast<double>(word >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
      out[start + j] = std::fabs(u) < t.ratio[i] ? u * t.x[i] : ziggurat_slow(rng, t, i, u);
    }
  }
}

// Bernoulli draws from 32-bit uniforms, two per word: a resolution of 2^-32 on the probabilities is far
// below anything a Gibbs chain resolves, and halves the generator's share of a sampling step.
constexpr double k2m32 = 0x1.0p-32;

// 1.0 when below, else 0.0, through a bit mask: a branch here would be mispredicted half the time (the
// outcomes are random), which measured as the largest cost of a sampling step.
inline double indicator(bool below) {
  return std::bit_cast<double>(-static_cast<std::uint64_t>(below) & 0x3FF0000000000000ULL);
}

// exp(x) in single precision for x in [-87, 88] (relative error about 2e-7): Cody-Waite reduction by
// ln 2 and Cephes' expf polynomial, written with plain arithmetic and bit casts so that the compiler
// vectorises the loop around it on any x86-64 (SSE2 has every operation needed). Eigen's double exp on
// SSE2 measured 5 ns per value, libm's expf 1.7 ns.
inline float exp_approx(float x) {
  constexpr float kShift = 12582912.0f;  // 1.5 * 2^23: adding it rounds to an integer held in the low bits
  const float t = x * 1.44269504088896341f + kShift;
  const float k = t - kShift;
  const float r = (x - k * 0.693359375f) - k * -2.12194440e-4f;  // ln 2 = 0.693359375 - 2.12194440e-4
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * (r * r) + r + 1.0f;
  // 2^k from the bits of t: bits(t) = bits(kShift) + k.
  const std::int32_t bits = (std::bit_cast<std::int32_t>(t) - std::bit_cast<std::int32_t>(kShift) + 127) << 23;
  return p * std::bit_cast<float>(bits);
}

// a holds pre-activations; replaced in place by h ~ Bernoulli(sigmoid(a)), tested as u * (1 + exp(-a)) < 1
// (no division). exp runs in single precision, chunk by chunk: a relative error of 2e-7 on a probability is
// invisible to sampling. Clamping is harmless: exp(-a) = e^88 gives h = 0 but for u < 6e-39 (u = 0: once
// in 2^32), e^-87 gives h = 1. Element k of a chunk takes the high half of word k / 2 when k is even, the
// low half when odd.
inline double bernoulli_draw(double a, std::uint64_t word, bool high) {
  const double x = -a;
  const float e = exp_approx(static_cast<float>(x < -87.0 ? -87.0 : (x > 88.0 ? 88.0 : x)));
  const double u = static_cast<double>(high ? word >> 32 : word & 0xFFFFFFFFULL) * k2m32;
  return indicator(u * (1.0 + static_cast<double>(e)) < 1.0);
}

#if defined(__SSE2__)
// exp_approx on four floats: the same operations in the same order, so the same bits.
inline __m128 exp_approx4(__m128 x) {
  const __m128 shift = _mm_set1_ps(12582912.0f);
  const __m128 t = _mm_add_ps(_mm_mul_ps(x, _mm_set1_ps(1.44269504088896341f)), shift);
  const __m128 k = _mm_sub_ps(t, shift);
  const __m128 r =
      _mm_sub_ps(_mm_sub_ps(x, _mm_mul_ps(k, _mm_set1_ps(0.693359375f))), _mm_mul_ps(k, _mm_set1_ps(-2.12194440e-4f)));
  __m128 p = _mm_set1_ps(1.9875691500e-4f);
  p = _mm_add_ps(_mm_mul_ps(p, r), _mm_set1_ps(1.3981999507e-3f));
  p = _mm_add_ps(_mm_mul_ps(p, r), _mm_set1_ps(8.3334519073e-3f));
  p = _mm_add_ps(_mm_mul_ps(p, r), _mm_set1_ps(4.1665795894e-2f));
  p = _mm_add_ps(_mm_mul_ps(p, r), _mm_set1_ps(1.6666665459e-1f));
  p = _mm_add_ps(_mm_mul_ps(p, r), _mm_set1_ps(5.0000001201e-1f));
  p = _mm_add_ps(_mm_add_ps(_mm_mul_ps(p, _mm_mul_ps(r, r)), r), _mm_set1_ps(1.0f));
  const __m128i bits = _mm_slli_epi32(
      _mm_add_epi32(_mm_sub_epi32(_mm_castps_si128(t), _mm_castps_si128(shift)), _mm_set1_epi32(127)), 23);
  return _mm_mul_ps(p, _mm_castsi128_ps(bits));
}

// -a clamped into [-87, 88] for two doubles: max(-87, x) and min(88, x) return x when it is NaN, as the
// scalar conditionals do.
inline __m128d negated_clamped2(const double* a) {
  const __m128d x = _mm_xor_pd(_mm_loadu_pd(a), _mm_set1_pd(-0.0));
  return _mm_min_pd(_mm_set1_pd(88.0), _mm_max_pd(_mm_set1_pd(-87.0), x));
}

// Two 32-bit values held in 64-bit lanes, as doubles times 2^-32 (exact: 2^52 + x is a double for x < 2^52).
inline __m128d u32_times_2m32(__m128i halves) {
  const __m128d d =
      _mm_sub_pd(_mm_castsi128_pd(_mm_or_si128(halves, _mm_set1_epi64x(0x4330000000000000LL))), _mm_set1_pd(0x1.0p52));
  return _mm_mul_pd(d, _mm_set1_pd(k2m32));
}
#endif

void bernoulli_from_preactivation(double* a, std::size_t n, Rng& rng) {
  constexpr std::size_t kChunk = 256;
  alignas(16) std::array<std::uint64_t, kChunk / 2> words;
  for (std::size_t start = 0; start < n; start += kChunk) {
    const std::size_t m = std::min(kChunk, n - start);
    double* out = a + start;
    rng.fill(words.data(), (m + 1) / 2);
    std::size_t k = 0;
#if defined(__SSE2__)
    // Four draws at a time (two words), every operation that of bernoulli_draw: the same bits, about a third
    // of the instructions.
    const __m128d one = _mm_set1_pd(1.0);
    for (; k + 4 <= m; k += 4) {
      const __m128 e = exp_approx4(
          _mm_movelh_ps(_mm_cvtpd_ps(negated_clamped2(out + k)), _mm_cvtpd_ps(negated_clamped2(out + k + 2))));
      const __m128d q01 = _mm_add_pd(one, _mm_cvtps_pd(e)), q23 = _mm_add_pd(one, _mm_cvtps_pd(_mm_movehl_ps(e, e)));
      const __m128i w = _mm_load_si128(reinterpret_cast<const __m128i*>(words.data() + k / 2));
      const __m128i high = _mm_srli_epi64(w, 32), low = _mm_and_si128(w, _mm_set1_epi64x(0xFFFFFFFFLL));
      const __m128d u01 = u32_times_2m32(_mm_unpacklo_epi64(high, low));
      const __m128d u23 = u32_times_2m32(_mm_unpackhi_epi64(high, low));
      _mm_storeu_pd(out + k, _mm_and_pd(_mm_cmplt_pd(_mm_mul_pd(u01, q01), one), one));
      _mm_storeu_pd(out + k + 2, _mm_and_pd(_mm_cmplt_pd(_mm_mul_pd(u23, q23), one), one));
    }
#endif
    for (; k < m; ++k) out[k] = bernoulli_draw(out[k], words[k / 2], k % 2 == 0);
  }
}

// The uniform of Bernoulli draw k from its word (two draws per word): in double the 32-bit half, high half
// first; in float 23 bits of the half, low half first, centred in its interval.
inline bool draw_below(double probability, std::uint64_t word, std::size_t k) {
  return static_cast<double>(k % 2 == 0 ? word >> 32 : word & 0xFFFFFFFFULL) * k2m32 < probability;
}
inline bool draw_below(float probability, std::uint64_t word, std::size_t k) {
  const auto lane = static_cast<std::uint32_t>(k % 2 == 0 ? word : word >> 32);
  return (static_cast<float>(lane >> 9) + 0.5f) * 0x1.0p-23f < probability;
}
inline void set_indicator(double& out, bool below) { out = indicator(below); }
inline void set_indicator(float& out, bool below) { out = below ? 1.0f : 0.0f; }

// h ~ Bernoulli(prob), elementwise.
template <typename Scalar>
void bernoulli_from_probabilities(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& prob, Rng& rng,
                                  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& h) {
  h.resize(prob.rows(), prob.cols());
  const Scalar* q = prob.data();
  Scalar* p = h.data();
  const std::size_t n = static_cast<std::size_t>(prob.size());
  std::array<std::uint64_t, kWordChunk> words;
  for (std::size_t start = 0; start < n; start += 2 * kWordChunk) {
    const std::size_t m = std::min(2 * kWordChunk, n - start);
    rng.fill(words.data(), (m + 1) / 2);
    for (std::size_t k = 0; k < m; ++k) set_indicator(p[start + k], draw_below(q[start + k], words[k / 2], k));
  }
}

// ---- the float RBM's samplers: SSE2 throughout, four lanes of 32 bits ----
//
// Uniforms are 23-bit (u = (x + 0.5) 2^-23, exact in float, never 0 or 1). Each kernel works on whole
// vectors; a tail is computed in a padded buffer by the same kernel, so every element has the one formula.

#if defined(__SSE2__)
// a * b + c, rounded twice (no fused multiply-add: the same bits on every x86-64).
inline __m128 mul_add(__m128 a, __m128 b, __m128 c) { return _mm_add_ps(_mm_mul_ps(a, b), c); }

// Four uniforms in (0, 1) from the top 23 bits of four 32-bit lanes.
inline __m128 open_uniform4(__m128i lanes) {
  return _mm_mul_ps(_mm_add_ps(_mm_cvtepi32_ps(_mm_srli_epi32(lanes, 9)), _mm_set1_ps(0.5f)), _mm_set1_ps(0x1.0p-23f));
}

// Natural log of four positive normal floats: Cephes' logf (relative error about 1e-7), as in sse_mathfun.
inline __m128 log4(__m128 x) {
  const __m128i bits = _mm_castps_si128(x);
  __m128 e =
      _mm_add_ps(_mm_cvtepi32_ps(_mm_sub_epi32(_mm_srli_epi32(bits, 23), _mm_set1_epi32(127))), _mm_set1_ps(1.0f));
  // The mantissa in [0.5, 1), then moved to [sqrt(1/2) - 1, sqrt(2) - 1) with e adjusted.
  x = _mm_or_ps(_mm_and_ps(x, _mm_castsi128_ps(_mm_set1_epi32(0x007FFFFF))), _mm_set1_ps(0.5f));
  const __m128 small = _mm_cmplt_ps(x, _mm_set1_ps(0.707106781186547524f));
  const __m128 tmp = _mm_and_ps(x, small);
  x = _mm_add_ps(_mm_sub_ps(x, _mm_set1_ps(1.0f)), tmp);
  e = _mm_sub_ps(e, _mm_and_ps(_mm_set1_ps(1.0f), small));
  const __m128 z = _mm_mul_ps(x, x);
  // The degree-8 polynomial by Estrin's scheme: a third of Horner's dependency chain, which set this kernel's
  // speed (measured 12.2 ns per eight normals with Horner).
  const __m128 p01 = mul_add(_mm_set1_ps(7.0376836292e-2f), x, _mm_set1_ps(-1.1514610310e-1f));
  const __m128 p23 = mul_add(_mm_set1_ps(1.1676998740e-1f), x, _mm_set1_ps(-1.2420140846e-1f));
  const __m128 p45 = mul_add(_mm_set1_ps(1.4249322787e-1f), x, _mm_set1_ps(-1.6668057665e-1f));
  const __m128 p67 = mul_add(_mm_set1_ps(2.0000714765e-1f), x, _mm_set1_ps(-2.4999993993e-1f));
  const __m128 p0_7 = mul_add(mul_add(p01, z, p23), _mm_mul_ps(z, z), mul_add(p45, z, p67));
  __m128 y = mul_add(p0_7, x, _mm_set1_ps(3.3333331174e-1f));
  y = _mm_mul_ps(_mm_mul_ps(y, x), z);
  y = _mm_add_ps(y, _mm_mul_ps(e, _mm_set1_ps(-2.12194440e-4f)));
  y = _mm_sub_ps(y, _mm_mul_ps(z, _mm_set1_ps(0.5f)));
  return _mm_add_ps(_mm_add_ps(x, y), _mm_mul_ps(e, _mm_set1_ps(0.693359375f)));
}

// Eight standard normals from four words: Box-Muller, radius sqrt(-2 log u1) from each word's high half,
// angle pi (u2 - 1/2) in (-pi/2, pi/2) from its low half, turned by pi (both normals negated) when bit 8 of the
// low half is set. sin and cos by their Taylor series to x^11 and x^12 (truncation below 6e-8 on the range).
// out[0..3] = r cos, out[4..7] = r sin.
inline void box_muller8(const std::uint64_t* words, float* out) {
  const __m128 a = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(words)));
  const __m128 b = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(words + 2)));
  const __m128i high = _mm_castps_si128(_mm_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1)));
  const __m128i low = _mm_castps_si128(_mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)));
  const __m128 r = _mm_sqrt_ps(_mm_mul_ps(_mm_set1_ps(-2.0f), log4(open_uniform4(high))));
  const __m128 x = _mm_mul_ps(_mm_sub_ps(open_uniform4(low), _mm_set1_ps(0.5f)), _mm_set1_ps(3.14159265358979f));
  // Both series as polynomials in x^2 by Estrin's scheme.
  const __m128 x2 = _mm_mul_ps(x, x), x4 = _mm_mul_ps(x2, x2);
  const __m128 s01 = mul_add(_mm_set1_ps(-2.5052108385e-8f), x2, _mm_set1_ps(2.7557319224e-6f));
  const __m128 s23 = mul_add(_mm_set1_ps(-1.9841269841e-4f), x2, _mm_set1_ps(8.3333333333e-3f));
  const __m128 sp = mul_add(mul_add(s01, x2, s23), x2, _mm_set1_ps(-1.6666666667e-1f));
  const __m128 s = _mm_add_ps(x, _mm_mul_ps(_mm_mul_ps(x, x2), sp));
  const __m128 c01 = mul_add(_mm_set1_ps(2.0876756988e-9f), x2, _mm_set1_ps(-2.7557319224e-7f));
  const __m128 c23 = mul_add(_mm_set1_ps(2.4801587302e-5f), x2, _mm_set1_ps(-1.3888888889e-3f));
  const __m128 c45 = mul_add(_mm_set1_ps(4.1666666667e-2f), x2, _mm_set1_ps(-0.5f));
  const __m128 cp = mul_add(mul_add(c01, x4, c23), x4, c45);
  const __m128 c = _mm_add_ps(_mm_set1_ps(1.0f), _mm_mul_ps(x2, cp));
  const __m128 sign = _mm_castsi128_ps(_mm_slli_epi32(_mm_srli_epi32(low, 8), 31));
  _mm_storeu_ps(out, _mm_xor_ps(_mm_mul_ps(r, c), sign));
  _mm_storeu_ps(out + 4, _mm_xor_ps(_mm_mul_ps(r, s), sign));
}
#endif

// n standard normals into out, eight per four words (a tail of n takes a whole group of words).
void standard_normals(Rng& rng, float* out, std::size_t n) {
#if defined(__SSE2__)
  constexpr std::size_t kGroups = kWordChunk / 4;
  std::array<std::uint64_t, kWordChunk> words;
  for (std::size_t start = 0; start < n; start += 8 * kGroups) {
    const std::size_t m = std::min(8 * kGroups, n - start);
    const std::size_t groups = (m + 7) / 8;
    rng.fill(words.data(), 4 * groups);
    for (std::size_t g = 0; g + 1 < groups || (g < groups && m % 8 == 0); ++g)
      box_muller8(words.data() + 4 * g, out + start + 8 * g);
    if (m % 8 != 0) {
      alignas(16) float last[8];
      box_muller8(words.data() + 4 * (groups - 1), last);
      std::copy(last, last + m % 8, out + start + 8 * (groups - 1));
    }
  }
#else
#error "the float RBM's samplers need SSE2 (x86-64)"
#endif
}

// a holds pre-activations; replaced in place by h ~ Bernoulli(sigmoid(a)), tested in float as
// u * (1 + exp(-a)) < 1 with a 23-bit u, four draws per two words (clamped as the double sampler's).
void bernoulli_from_preactivation(float* a, std::size_t n, Rng& rng) {
#if defined(__SSE2__)
  constexpr std::size_t kChunk = 512;
  std::array<std::uint64_t, kChunk / 2> words;
  auto draw4 = [](float* p, const std::uint64_t* w) {
    const __m128 x = _mm_xor_ps(_mm_loadu_ps(p), _mm_set1_ps(-0.0f));
    const __m128 e = exp_approx4(_mm_min_ps(_mm_set1_ps(88.0f), _mm_max_ps(_mm_set1_ps(-87.0f), x)));
    const __m128 u = open_uniform4(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w)));
    const __m128 one = _mm_set1_ps(1.0f);
    _mm_storeu_ps(p, _mm_and_ps(_mm_cmplt_ps(_mm_mul_ps(u, _mm_add_ps(one, e)), one), one));
  };
  for (std::size_t start = 0; start < n; start += kChunk) {
    const std::size_t m = std::min(kChunk, n - start);
    const std::size_t quads = (m + 3) / 4;
    rng.fill(words.data(), 2 * quads);
    std::size_t q = 0;
    for (; 4 * q + 4 <= m; ++q) draw4(a + start + 4 * q, words.data() + 2 * q);
    if (q < quads) {
      alignas(16) float last[4] = {0.0f, 0.0f, 0.0f, 0.0f};
      std::copy(a + start + 4 * q, a + start + m, last);
      draw4(last, words.data() + 2 * q);
      std::copy(last, last + (m - 4 * q), a + start + 4 * q);
    }
  }
#endif
}

// log(1 + exp(x)) without overflow.
inline double softplus(double x) { return std::max(x, 0.0) + std::log1p(std::exp(-std::fabs(x))); }

std::string index_text(Eigen::Index r, Eigen::Index c, bool matrix) {
  std::string s = "(";
  s += std::to_string(r);
  if (matrix) {
    s += ", ";
    s += std::to_string(c);
  }
  s += ")";
  return s;
}

// The first non-finite entry of m, as "(r, c) = value", or "" when all are finite.
template <typename Derived>
std::string first_non_finite(const Eigen::MatrixBase<Derived>& m, bool matrix) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c))) return index_text(r, c, matrix) + " = " + std::to_string(m(r, c));
  return "";
}

const char* convention_name(HiddenBiasConvention c) {
  return c == HiddenBiasConvention::plain ? "plain" : "over-variance";
}

}  // namespace

namespace {
template <typename Scalar>
void fill_normals(Rng& rng, Eigen::Ref<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> m) {
  if (m.outerStride() == m.rows()) {
    standard_normals(rng, m.data(), static_cast<std::size_t>(m.size()));
  } else {
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      standard_normals(rng, m.col(c).data(), static_cast<std::size_t>(m.rows()));
  }
}
}  // namespace

void fill_standard_normal(Rng& rng, Eigen::Ref<Eigen::MatrixXd> m) { fill_normals<double>(rng, m); }
void fill_standard_normal(Rng& rng, Eigen::Ref<Eigen::MatrixXf> m) { fill_normals<float>(rng, m); }

// ---- config ----

// The config's one field list (core/fields.hpp): JSON both ways, unknown keys, ranges.
template <typename V>
void visit(GaussianBernoulliRbmConfig& c, V&& v) {
  v("visible", c.visible, at_least(1));
  v("hidden", c.hidden, at_least(1));
  v("per_unit_variance", c.per_unit_variance);
  v("variance", c.variance, positive());
  v("learn_variance", c.learn_variance);
  v("min_variance", c.min_variance, positive());
  v("max_variance", c.max_variance);
  v("hidden_bias", c.hidden_bias,
    EnumNames<HiddenBiasConvention>{{"plain", HiddenBiasConvention::plain},
                                    {"over-variance", HiddenBiasConvention::over_variance}});
}

void GaussianBernoulliRbmConfig::validate() const {
  const std::string owner = kOwner;
  check_fields(*this, owner);
  require(std::isfinite(max_variance) && max_variance >= min_variance, owner + ".max_variance", max_variance,
          "must be finite and >= min_variance");
  if (learn_variance)
    require(variance >= min_variance && variance <= max_variance, owner + ".variance", variance,
            "must lie in [min_variance, max_variance] when the variance is learned");
  require(!(per_unit_variance && hidden_bias == HiddenBiasConvention::over_variance), owner + ".hidden_bias",
          std::string(convention_name(hidden_bias)), "over-variance needs a shared variance (per_unit_variance false)");
}

GaussianBernoulliRbmConfig GaussianBernoulliRbmConfig::from_json(const nlohmann::json& j) {
  GaussianBernoulliRbmConfig c;
  read_fields(j, kOwner, c);
  c.validate();
  return c;
}

nlohmann::json GaussianBernoulliRbmConfig::to_json() const { return fields_to_json(*this); }

void CdSettings::validate() const {
  require(steps >= 1, "cd.steps", steps, "must be >= 1");
  require(std::isfinite(learning_rate) && learning_rate > 0.0, "cd.learning_rate", learning_rate,
          "must be finite and > 0");
  require(momentum >= 0.0 && momentum < 1.0, "cd.momentum", momentum, "must be in [0, 1)");
  require(std::isfinite(weight_decay) && weight_decay >= 0.0, "cd.weight_decay", weight_decay,
          "must be finite and >= 0");
  require(std::isfinite(max_gradient_norm) && max_gradient_norm >= 0.0, "cd.max_gradient_norm", max_gradient_norm,
          "must be finite and >= 0 (0: no clipping)");
  require(std::isfinite(gradient_scale) && gradient_scale > 0.0, "cd.gradient_scale", gradient_scale,
          "must be finite and > 0");
}

// ---- construction, parameters ----

template <typename Scalar>
BasicGaussianBernoulliRbm<Scalar>::BasicGaussianBernoulliRbm(GaussianBernoulliRbmConfig config) : config_(config) {
  config_.validate();
  const Eigen::Index d = config_.visible, h = config_.hidden;
  w_ = Matrix::Zero(d, h);
  b_ = Vector::Zero(h);
  c_ = Vector::Zero(d);
  var_ = Vector::Constant(d, static_cast<Scalar>(config_.variance));
  reset_velocities();
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::reset_velocities() {
  vel_w_ = Matrix::Zero(w_.rows(), w_.cols());
  vel_b_ = Vector::Zero(b_.size());
  vel_c_ = Vector::Zero(c_.size());
  vel_log_var_ = Vector::Zero(config_.per_unit_variance ? config_.visible : 1);
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::initialize(Rng& rng, double weight_sd) {
  if (!(std::isfinite(weight_sd) && weight_sd >= 0.0))
    throw ConfigError(std::string(kOwner) + ".weight_sd", std::to_string(weight_sd), "must be finite and >= 0");
  for (Eigen::Index j = 0; j < w_.cols(); ++j)
    for (Eigen::Index i = 0; i < w_.rows(); ++i) w_(i, j) = static_cast<Scalar>(weight_sd * rng.normal());
  b_.setZero();
  c_.setZero();
  reset_velocities();
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::refresh() {
  inv_var_ = var_.cwiseInverse();
  sd_ = var_.cwiseSqrt();
  w_over_var_.noalias() = inv_var_.asDiagonal() * w_;
  if (config_.hidden_bias == HiddenBiasConvention::over_variance)
    hidden_bias_eff_ = (b_ * inv_var_[0]).transpose();
  else
    hidden_bias_eff_ = b_.transpose();
}

namespace {
template <typename Derived>
void check_setter(const Eigen::MatrixBase<Derived>& m, Eigen::Index rows, Eigen::Index cols, const char* field) {
  if (m.rows() != rows || m.cols() != cols)
    throw ConfigError(std::string(kOwner) + "." + field, std::to_string(m.rows()) + "x" + std::to_string(m.cols()),
                      "must be " + std::to_string(rows) + "x" + std::to_string(cols));
  const std::string bad = first_non_finite(m, cols > 1);
  if (!bad.empty()) throw ConfigError(std::string(kOwner) + "." + field, bad, "must be finite");
}
}  // namespace

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_weights(const Matrix& w) {
  check_setter(w, config_.visible, config_.hidden, "weights");
  w_ = w;
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_hidden_bias(const Vector& b) {
  check_setter(b, config_.hidden, 1, "hidden_bias");
  b_ = b;
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_visible_bias(const Vector& c) {
  check_setter(c, config_.visible, 1, "visible_bias");
  c_ = c;
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_variance(const Vector& variance) {
  const Eigen::Index n = config_.per_unit_variance ? config_.visible : 1;
  check_setter(variance, n, 1, "variance");
  if ((variance.array() <= Scalar(0)).any())
    throw ConfigError(std::string(kOwner) + ".variance", std::to_string(variance.minCoeff()), "must be > 0");
  var_ = n == 1 ? Vector::Constant(config_.visible, variance[0]) : variance;
  refresh();
}

// ---- conditionals and sampling ----

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::hidden_probabilities(const Eigen::Ref<const Matrix>& v, Matrix& p) const {
  p.resize(v.rows(), config_.hidden);
  p.noalias() = v * w_over_var_;
  p.rowwise() += hidden_bias_eff_;
  p.array() = ((-p.array()).exp() + Scalar(1)).inverse();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::visible_mean(const Eigen::Ref<const Matrix>& h, Matrix& mean) const {
  mean.resize(h.rows(), config_.visible);
  mean.noalias() = h * w_.transpose();
  mean.rowwise() += c_.transpose();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::sample_hidden(const Eigen::Ref<const Matrix>& v, Rng& rng, Matrix& h) const {
  h.resize(v.rows(), config_.hidden);
  h.noalias() = v * w_over_var_;
  h.rowwise() += hidden_bias_eff_;
  bernoulli_from_preactivation(h.data(), static_cast<std::size_t>(h.size()), rng);
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::sample_visible(const Eigen::Ref<const Matrix>& h, Rng& rng, Matrix& v,
                                                       const Vector& extra_variance) const {
  const Eigen::Index d = config_.visible;
  if (extra_variance.size() != 0 && extra_variance.size() != d)
    throw std::invalid_argument(std::string(kOwner) + ": extra_variance has size " +
                                std::to_string(extra_variance.size()) + ", expected 0 or " + std::to_string(d));
  v.resize(h.rows(), d);
  v.noalias() = h * w_.transpose();
  // The normals go to a per-thread workspace first, so that drawing them is one tight loop and adding them
  // one vectorised expression per column.
  thread_local Matrix noise;  // one per Scalar
  noise.resize(v.rows(), d);
  standard_normals(rng, noise.data(), static_cast<std::size_t>(noise.size()));
  for (Eigen::Index i = 0; i < d; ++i) {
    const Scalar sd = extra_variance.size() == 0 ? sd_[i] : std::sqrt(var_[i] + extra_variance[i]);
    v.col(i).array() = (v.col(i).array() + c_[i]) + sd * noise.col(i).array();
  }
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::gibbs_step(Matrix& v, Matrix& h, Rng& rng, const Vector& extra_variance) const {
  if (v.cols() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": chains have " + std::to_string(v.cols()) +
                                " columns, expected " + std::to_string(config_.visible));
  sample_hidden(v, rng, h);
  sample_visible(h, rng, v, extra_variance);
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::gibbs_step(Vector& v, Rng& rng) const {
  if (v.size() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": the chain has size " + std::to_string(v.size()) +
                                ", expected " + std::to_string(config_.visible));
  Matrix chain = v.transpose();
  Matrix h;
  gibbs_step(chain, h, rng);
  v = chain.row(0).transpose();
}

// ---- training ----

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::cd_update(const Eigen::Ref<const Matrix>& data, const CdSettings& s, Rng& rng) {
  s.validate();
  const std::uint64_t update = updates_ + 1;
  const std::string where =
      std::string(kOwner) + ": CD-" + std::to_string(s.steps) + " update " + std::to_string(update);
  if (data.cols() != config_.visible)
    throw std::invalid_argument(where + ": the data has " + std::to_string(data.cols()) + " columns, expected " +
                                std::to_string(config_.visible));
  if (data.rows() == 0) throw std::invalid_argument(where + ": the data has no rows");
  for (Eigen::Index r = 0; r < data.rows(); ++r)
    if (!data.row(r).allFinite())
      throw std::invalid_argument(where + ": data row " + std::to_string(r) + " is not finite");
  const Scalar inv_batch = Scalar(1) / static_cast<Scalar>(data.rows());
  // The settings in Scalar (the same values in double).
  const auto gradient_scale = static_cast<Scalar>(s.gradient_scale), weight_decay = static_cast<Scalar>(s.weight_decay),
             momentum = static_cast<Scalar>(s.momentum), learning_rate = static_cast<Scalar>(s.learning_rate),
             max_gradient_norm = static_cast<Scalar>(s.max_gradient_norm);
  const bool over_var = config_.hidden_bias == HiddenBiasConvention::over_variance;

  // Positive phase on the data, negative phase after k Gibbs sweeps started from it.
  hidden_probabilities(data, p0_);
  bernoulli_from_probabilities(p0_, rng, h_);
  for (int step = 1; step <= s.steps; ++step) {
    if (s.sample_visible)
      sample_visible(h_, rng, vk_);
    else
      visible_mean(h_, vk_);
    hidden_probabilities(vk_, pk_);
    if (step < s.steps) bernoulli_from_probabilities(pk_, rng, h_);
  }

  // Gradient of the mean log-likelihood (CD estimate), times gradient_scale.
  grad_w_.resize(w_.rows(), w_.cols());
  grad_w_.noalias() = data.transpose() * p0_;
  grad_w_.noalias() -= vk_.transpose() * pk_;
  grad_w_ = (inv_batch * gradient_scale) * (inv_var_.asDiagonal() * grad_w_);
  if (s.weight_decay > 0.0) grad_w_ -= weight_decay * w_;
  const Scalar kappa_inv = over_var ? inv_var_[0] : Scalar(1);
  Vector grad_b = ((p0_.colwise().sum() - pk_.colwise().sum()).transpose()) * (inv_batch * gradient_scale * kappa_inv);
  Vector grad_c =
      ((data.colwise().sum() - vk_.colwise().sum()).transpose()).cwiseProduct(inv_var_) * (inv_batch * gradient_scale);
  Vector grad_log_var = Vector::Zero(vel_log_var_.size());
  if (config_.learn_variance) {
    // -dE/d(log s_i^2) = (v_i - c_i)^2 / (2 s_i^2) - v_i (W h)_i / s_i^2  [- b.h / s^2 with over-variance],
    // with h replaced by p(h | v), its exact conditional expectation (the term is linear in h).
    auto phase = [&](const Eigen::Ref<const Matrix>& v, const Matrix& p) {
      Matrix wh = p * w_.transpose();
      Eigen::Array<Scalar, Eigen::Dynamic, Eigen::Dynamic> centred = v.array().rowwise() - c_.transpose().array();
      Eigen::Array<Scalar, Eigen::Dynamic, Eigen::Dynamic> term =
          (0.5 * centred.square() - v.array() * wh.array()).rowwise() * inv_var_.transpose().array();
      Vector per_unit = term.colwise().sum().transpose().matrix();
      if (config_.per_unit_variance) return per_unit;
      Scalar total = per_unit.sum();
      if (over_var) total -= (p * b_).sum() * inv_var_[0];
      return Vector::Constant(1, total).eval();
    };
    grad_log_var = (phase(data, p0_) - phase(vk_, pk_)) * (inv_batch * gradient_scale);
  }

  auto fail = [&](const std::string& parameter, const std::string& detail, const std::string& cause) {
    throw RbmNumericalError(where + " " + cause + " " + parameter + " non-finite (" + parameter + detail +
                                "); the RBM keeps its parameters from before this update",
                            update, parameter);
  };
  auto check_gradient = [&](const Matrix& g, const char* name, bool matrix) {
    const std::string bad = first_non_finite(g, matrix);
    if (!bad.empty()) fail(std::string("gradient of ") + name, bad, "has a");
  };
  check_gradient(grad_w_, "W", true);
  check_gradient(grad_b, "b", false);
  check_gradient(grad_c, "c", false);
  check_gradient(grad_log_var, "log_variance", false);

  if (s.max_gradient_norm > 0.0) {
    const Scalar norm =
        std::sqrt(grad_w_.squaredNorm() + grad_b.squaredNorm() + grad_c.squaredNorm() + grad_log_var.squaredNorm());
    if (norm > max_gradient_norm) {
      const Scalar factor = max_gradient_norm / norm;
      grad_w_ *= factor;
      grad_b *= factor;
      grad_c *= factor;
      grad_log_var *= factor;
    }
  }

  // Compute everything new first and commit only when all of it is finite.
  new_vel_w_.resize(w_.rows(), w_.cols());
  new_vel_w_ = momentum * vel_w_ + learning_rate * grad_w_;
  new_w_ = w_ + new_vel_w_;
  Vector new_vel_b = momentum * vel_b_ + learning_rate * grad_b;
  Vector new_b = b_ + new_vel_b;
  Vector new_vel_c = momentum * vel_c_ + learning_rate * grad_c;
  Vector new_c = c_ + new_vel_c;
  Vector new_vel_log_var = vel_log_var_;
  Vector new_var = var_;
  if (config_.learn_variance) {
    new_vel_log_var = momentum * vel_log_var_ + learning_rate * grad_log_var;
    const auto lo = static_cast<Scalar>(std::log(config_.min_variance)),
               hi = static_cast<Scalar>(std::log(config_.max_variance));
    for (Eigen::Index i = 0; i < new_var.size(); ++i) {
      const Eigen::Index k = config_.per_unit_variance ? i : 0;
      const Scalar log_var = std::log(var_[i]) + new_vel_log_var[k];
      // std::clamp would pass a NaN through silently; the finiteness check below must see it.
      new_var[i] = std::isnan(log_var) ? log_var : std::exp(std::clamp(log_var, lo, hi));
    }
  }
  auto check_parameter = [&](const Matrix& m, const char* name, bool matrix) {
    const std::string bad = first_non_finite(m, matrix);
    if (!bad.empty()) fail(name, bad, "would make");
  };
  check_parameter(new_w_, "W", true);
  check_parameter(new_vel_w_, "velocity of W", true);
  check_parameter(new_b, "b", false);
  check_parameter(new_c, "c", false);
  check_parameter(new_var, "variance", false);

  std::swap(w_, new_w_);
  std::swap(vel_w_, new_vel_w_);
  b_ = new_b;
  vel_b_ = new_vel_b;
  c_ = new_c;
  vel_c_ = new_vel_c;
  var_ = new_var;
  vel_log_var_ = new_vel_log_var;
  updates_ = update;
  refresh();
}

// ---- energies and exact quantities, in double whatever Scalar is ----

template <typename Scalar>
struct BasicGaussianBernoulliRbm<Scalar>::Exact {
  Eigen::MatrixXd w, w_over_var;
  Eigen::VectorXd c, var, inv_var;
  Eigen::RowVectorXd hidden_bias_eff;

  // Log of the unnormalised mixture weight of hidden state h, and its component mean c + W h. Summed column by
  // column (not by Gray-code increments) so that every state is as exact as a fresh sum.
  double hidden_state_log_weight(std::uint64_t state, Eigen::VectorXd& mean) const {
    Eigen::VectorXd wh = Eigen::VectorXd::Zero(w.rows());
    double bias = 0.0;
    for (Eigen::Index j = 0; j < w.cols(); ++j)
      if ((state >> j) & 1U) {
        wh += w.col(j);
        bias += hidden_bias_eff[j];
      }
    double quadratic = 0.0;
    for (Eigen::Index i = 0; i < wh.size(); ++i) quadratic += (wh[i] * wh[i] + 2.0 * c[i] * wh[i]) * 0.5 * inv_var[i];
    mean = c + wh;
    return bias + quadratic;
  }
};

// In double the same operations as refresh(), so the same values as the caches.
template <typename Scalar>
typename BasicGaussianBernoulliRbm<Scalar>::Exact BasicGaussianBernoulliRbm<Scalar>::exact_parameters() const {
  Exact e;
  e.w = w_.template cast<double>();
  e.c = c_.template cast<double>();
  e.var = var_.template cast<double>();
  e.inv_var = e.var.cwiseInverse();
  e.w_over_var.noalias() = e.inv_var.asDiagonal() * e.w;
  const Eigen::VectorXd b = b_.template cast<double>();
  if (config_.hidden_bias == HiddenBiasConvention::over_variance)
    e.hidden_bias_eff = (b * e.inv_var[0]).transpose();
  else
    e.hidden_bias_eff = b.transpose();
  return e;
}

template <typename Scalar>
Eigen::VectorXd BasicGaussianBernoulliRbm<Scalar>::free_energy(const Eigen::Ref<const Matrix>& v) const {
  if (v.cols() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": free_energy of rows of width " + std::to_string(v.cols()) +
                                ", expected " + std::to_string(config_.visible));
  const Exact e = exact_parameters();
  const auto vd = v.template cast<double>();
  Eigen::MatrixXd a = vd * e.w_over_var;
  a.rowwise() += e.hidden_bias_eff;
  Eigen::VectorXd f(v.rows());
  for (Eigen::Index r = 0; r < v.rows(); ++r) {
    double quadratic = 0.0;
    for (Eigen::Index i = 0; i < v.cols(); ++i) {
      const double d = vd(r, i) - e.c[i];
      quadratic += d * d * 0.5 * e.inv_var[i];
    }
    double soft = 0.0;
    for (Eigen::Index j = 0; j < a.cols(); ++j) soft += softplus(a(r, j));
    f[r] = quadratic - soft;
  }
  return f;
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::check_exact(const char* what) const {
  if (config_.hidden > kMaxExactHidden)
    throw std::domain_error(std::string(kOwner) + ": " + what +
                            " enumerates 2^H hidden states and is refused for H = " + std::to_string(config_.hidden) +
                            " > " + std::to_string(kMaxExactHidden));
}

template <typename Scalar>
double BasicGaussianBernoulliRbm<Scalar>::log_partition() const {
  check_exact("log_partition");
  const Exact e = exact_parameters();
  const std::uint64_t states = std::uint64_t{1} << config_.hidden;
  std::vector<double> log_w(states);
  Eigen::VectorXd mean;
  double max_w = -std::numeric_limits<double>::infinity();
  for (std::uint64_t s = 0; s < states; ++s) {
    log_w[s] = e.hidden_state_log_weight(s, mean);
    max_w = std::max(max_w, log_w[s]);
  }
  double sum = 0.0;
  for (double lw : log_w) sum += std::exp(lw - max_w);
  constexpr double kLog2Pi = 1.8378770664093454836;
  return 0.5 * static_cast<double>(config_.visible) * kLog2Pi + 0.5 * e.var.array().log().sum() + max_w + std::log(sum);
}

template <typename Scalar>
Eigen::VectorXd BasicGaussianBernoulliRbm<Scalar>::log_likelihood(const Eigen::Ref<const Matrix>& v) const {
  check_exact("log_likelihood");
  const double log_z = log_partition();
  return (-free_energy(v)).array() - log_z;
}

template <typename Scalar>
RbmExactMoments BasicGaussianBernoulliRbm<Scalar>::exact_moments() const {
  check_exact("exact_moments");
  const Exact e = exact_parameters();
  const std::uint64_t states = std::uint64_t{1} << config_.hidden;
  std::vector<double> log_w(states);
  Eigen::VectorXd mean;
  double max_w = -std::numeric_limits<double>::infinity();
  for (std::uint64_t s = 0; s < states; ++s) {
    log_w[s] = e.hidden_state_log_weight(s, mean);
    max_w = std::max(max_w, log_w[s]);
  }
  double total = 0.0;
  for (double& lw : log_w) total += (lw = std::exp(lw - max_w));
  RbmExactMoments m;
  m.visible_mean = Eigen::VectorXd::Zero(config_.visible);
  m.visible_second_moment = Eigen::MatrixXd::Zero(config_.visible, config_.visible);
  m.hidden_mean = Eigen::VectorXd::Zero(config_.hidden);
  for (std::uint64_t s = 0; s < states; ++s) {
    e.hidden_state_log_weight(s, mean);
    const double p = log_w[s] / total;
    m.visible_mean += p * mean;
    m.visible_second_moment.noalias() += p * (mean * mean.transpose());
    for (int j = 0; j < config_.hidden; ++j)
      if ((s >> j) & 1U) m.hidden_mean[j] += p;
  }
  m.visible_second_moment.diagonal() += e.var;
  return m;
}

// ---- state ----

namespace {
template <typename Scalar>
constexpr const char* precision_name() {
  return std::is_same_v<Scalar, float> ? "float" : "double";
}
}  // namespace

template <typename Scalar>
nlohmann::json BasicGaussianBernoulliRbm<Scalar>::to_json() const {
  // cast<double>() of a double matrix is the matrix itself.
  nlohmann::json j = {{"config", config_.to_json()},
                      {"W", matrix_to_json(w_.template cast<double>())},
                      {"b", vector_to_json(b_.template cast<double>())},
                      {"c", vector_to_json(c_.template cast<double>())},
                      {"variance", vector_to_json(var_.template cast<double>())},
                      {"updates", updates_},
                      {"velocity",
                       {{"W", matrix_to_json(vel_w_.template cast<double>())},
                        {"b", vector_to_json(vel_b_.template cast<double>())},
                        {"c", vector_to_json(vel_c_.template cast<double>())},
                        {"log_variance", vector_to_json(vel_log_var_.template cast<double>())}}}};
  if constexpr (std::is_same_v<Scalar, float>) j["precision"] = "float";
  return j;
}

template <typename Scalar>
BasicGaussianBernoulliRbm<Scalar> BasicGaussianBernoulliRbm<Scalar>::from_json(const nlohmann::json& j) {
  try {
    const nlohmann::json saved_precision = j.is_object() && j.contains("precision") ? j.at("precision") : "double";
    if (saved_precision != "double" && saved_precision != "float")
      throw StateError(std::string(kOwner) + ": saved 'precision' = " + saved_precision.dump() +
                       ": must be \"double\" (or absent) or \"float\"");
    if (saved_precision != precision_name<Scalar>())
      throw StateError(std::string(kOwner) + ": the saved RBM is in " + saved_precision.get<std::string>() +
                       " precision, this one in " + precision_name<Scalar>());
    BasicGaussianBernoulliRbm rbm(GaussianBernoulliRbmConfig::from_json(j.at("config")));
    const Eigen::Index d = rbm.config_.visible, h = rbm.config_.hidden;
    auto expect = [](bool ok, const std::string& what) {
      if (!ok) throw StateError(std::string(kOwner) + ": saved " + what + " has the wrong size");
    };
    auto matrix = [](const nlohmann::json& m, const char* what) -> Matrix {
      return matrix_from_json(m, what).template cast<Scalar>();
    };
    auto vector = [](const nlohmann::json& m, const char* what) -> Vector {
      return vector_from_json(m, what).template cast<Scalar>();
    };
    rbm.w_ = matrix(j.at("W"), "W");
    expect(rbm.w_.rows() == d && rbm.w_.cols() == h, "W");
    rbm.b_ = vector(j.at("b"), "b");
    expect(rbm.b_.size() == h, "b");
    rbm.c_ = vector(j.at("c"), "c");
    expect(rbm.c_.size() == d, "c");
    rbm.var_ = vector(j.at("variance"), "variance");
    expect(rbm.var_.size() == d, "variance");
    rbm.updates_ = count_from_json(j.at("updates"), "updates");
    const nlohmann::json& vel = j.at("velocity");
    rbm.vel_w_ = matrix(vel.at("W"), "velocity.W");
    expect(rbm.vel_w_.rows() == d && rbm.vel_w_.cols() == h, "velocity.W");
    rbm.vel_b_ = vector(vel.at("b"), "velocity.b");
    expect(rbm.vel_b_.size() == h, "velocity.b");
    rbm.vel_c_ = vector(vel.at("c"), "velocity.c");
    expect(rbm.vel_c_.size() == d, "velocity.c");
    rbm.vel_log_var_ = vector(vel.at("log_variance"), "velocity.log_variance");
    expect(rbm.vel_log_var_.size() == (rbm.config_.per_unit_variance ? d : 1), "velocity.log_variance");
    // Checked in double after the conversion: a value beyond float's range is infinite here.
    using state_checks::Sign;
    state_checks::require_finite(rbm.w_.template cast<double>(), kOwner, "W");
    state_checks::require_finite(rbm.b_.template cast<double>(), kOwner, "b");
    state_checks::require_finite(rbm.c_.template cast<double>(), kOwner, "c");
    state_checks::require_finite(rbm.var_.template cast<double>(), kOwner, "variance", Sign::positive);
    state_checks::require_finite(rbm.vel_w_.template cast<double>(), kOwner, "velocity.W");
    state_checks::require_finite(rbm.vel_b_.template cast<double>(), kOwner, "velocity.b");
    state_checks::require_finite(rbm.vel_c_.template cast<double>(), kOwner, "velocity.c");
    state_checks::require_finite(rbm.vel_log_var_.template cast<double>(), kOwner, "velocity.log_variance");
    rbm.refresh();
    return rbm;
  } catch (const StateError&) {
    throw;
  } catch (const std::exception& e) {
    throw StateError(std::string(kOwner) + ": the saved state is malformed: " + e.what());
  }
}

template class BasicGaussianBernoulliRbm<double>;
template class BasicGaussianBernoulliRbm<float>;

}  // namespace compctl
