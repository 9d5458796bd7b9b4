#pragma once
/// The RBM's random draws in bulk: 64-bit words from eight xoshiro256** lanes stepped together, the double
/// ziggurat, the float Box-Muller and the Bernoulli draws. The vector kernels have a portable build, an AVX2 one
/// and an AVX-512 one of the same code, which give the same bits (docs/rbm-es.md, "Samplers").
#include <compctl/core/rng.hpp>
#include <cstddef>
#include <cstdint>

namespace compctl::detail {

/// Which build of the vector kernels runs.
enum class SamplerBuild {
  portable,  ///< x86-64's baseline (SSE2)
  avx2,      ///< on CPUs with AVX2
  avx512,    ///< on CPUs with AVX-512 F, VL, DQ and BW
};

/// Whether this CPU can run build.
bool sampler_build_runs(SamplerBuild build);
/// The widest build this CPU runs: what the RBM uses.
SamplerBuild fastest_sampler_build();

/// A call that needs at least this many words draws them from eight lanes seeded from one word of rng;
/// a smaller one takes them from rng itself (seeding the lanes costs about 40 words' time).
inline constexpr std::size_t kLaneMinimumWords = 64;

/// n standard normals (the ziggurat, 1024 layers), one word each.
void standard_normals(Rng& rng, double* out, std::size_t n, SamplerBuild build = fastest_sampler_build());
/// n standard normals (Box-Muller in single precision), eight per four words; |z| <= 5.77.
void standard_normals(Rng& rng, float* out, std::size_t n, SamplerBuild build = fastest_sampler_build());

/// a holds pre-activations; replaced in place by h ~ Bernoulli(sigmoid(a)), computed in single precision for
/// either storage type: u (1 + exp(-a)) < 1 with a 23-bit uniform u, two draws per word.
void bernoulli_from_preactivation(double* a, std::size_t n, Rng& rng, SamplerBuild build = fastest_sampler_build());
void bernoulli_from_preactivation(float* a, std::size_t n, Rng& rng, SamplerBuild build = fastest_sampler_build());

}  // namespace compctl::detail
