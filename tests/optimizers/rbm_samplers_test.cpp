#include <gtest/gtest.h>

#include <compctl/optimizers/detail/rbm_samplers.hpp>
#include <limits>
#include <string>
#include <vector>

// The RBM's bulk samplers (optimizers/rbm_samplers.cpp): every build gives the portable build's bits, and a call
// takes its words where the rule says. Their distributions are tested through the RBM
// (gaussian_bernoulli_rbm_test.cpp), which runs the fastest build.
namespace compctl::detail {
namespace {

const char* name(SamplerBuild build) {
  return build == SamplerBuild::avx512 ? "avx512" : build == SamplerBuild::avx2 ? "avx2" : "portable";
}

// Counts around the vector widths, the chunk of 256 words and the lanes' minimum of 64 words.
const std::size_t kCounts[] = {1, 3, 7, 8, 9, 31, 63, 64, 65, 127, 128, 129, 255, 256, 257, 511, 513, 1000, 4099};

// Pre-activations over the sigmoid's range, past the clamps at -87 and 88, and a NaN.
template <typename S>
std::vector<S> preactivations(std::size_t n) {
  std::vector<S> a(n);
  for (std::size_t k = 0; k < n; ++k) a[k] = static_cast<S>((static_cast<double>(k % 53) - 26.0) * 0.41);
  if (n > 5) a[5] = static_cast<S>(-200.0);
  if (n > 6) a[6] = static_cast<S>(200.0);
  if (n > 7) a[7] = std::numeric_limits<S>::quiet_NaN();
  return a;
}

// Runs every sampler on every count with one build and records the outputs' bytes and the generator after each.
std::string draw_everything(SamplerBuild build) {
  Rng rng(2024);
  std::string bytes;
  auto record = [&](const auto& v) {
    bytes.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0]));
    bytes += std::to_string(Rng(rng).next());
  };
  for (std::size_t n : kCounts) {
    std::vector<double> d(n);
    standard_normals(rng, d.data(), n, build);
    record(d);
    std::vector<float> f(n);
    standard_normals(rng, f.data(), n, build);
    record(f);
    std::vector<double> hd = preactivations<double>(n);
    bernoulli_from_preactivation(hd.data(), n, rng, build);
    record(hd);
    std::vector<float> hf = preactivations<float>(n);
    bernoulli_from_preactivation(hf.data(), n, rng, build);
    record(hf);
  }
  return bytes;
}

TEST(RbmSamplers, EveryBuildGivesThePortableBits) {
  const std::string portable = draw_everything(SamplerBuild::portable);
  int compared = 0;
  for (SamplerBuild build : {SamplerBuild::avx2, SamplerBuild::avx512}) {
    if (!sampler_build_runs(build)) continue;
    EXPECT_TRUE(draw_everything(build) == portable) << name(build) << " differs from the portable build";
    ++compared;
  }
  if (compared == 0) GTEST_SKIP() << "this CPU runs only the portable build";
}

TEST(RbmSamplers, FastestBuildIsOneThisCpuRuns) {
  EXPECT_TRUE(sampler_build_runs(fastest_sampler_build())) << name(fastest_sampler_build());
  EXPECT_TRUE(sampler_build_runs(SamplerBuild::portable));
}

TEST(RbmSamplers, SmallCallsTakeWordsFromTheGeneratorAndLargeOnesOneSeed) {
  // Bernoulli draws take whole groups of eight draws, four words each: 120 draws need 60 words, below the lanes'
  // minimum, so they come from rng itself; 128 draws need 64, so rng gives one word, the lanes' seed.
  static_assert(kLaneMinimumWords == 64);
  for (SamplerBuild build : {SamplerBuild::portable, fastest_sampler_build()}) {
    Rng rng(5), expected(5);
    std::vector<double> a(120, 0.0);
    bernoulli_from_preactivation(a.data(), a.size(), rng, build);
    std::vector<std::uint64_t> words(60);
    expected.fill(words.data(), words.size());
    EXPECT_TRUE(rng == expected) << name(build) << ": 120 draws";
    // The draws use the words' 32-bit halves, low half first: at a = 0 draw k is 1 when half k < 2^31.
    for (std::size_t k = 0; k < a.size(); ++k) {
      const auto half = static_cast<std::uint32_t>(k % 2 == 0 ? words[k / 2] : words[k / 2] >> 32);
      EXPECT_EQ(a[k], half < 0x80000000U ? 1.0 : 0.0) << name(build) << ": draw " << k;
    }
    std::vector<double> b(128, 0.0);
    bernoulli_from_preactivation(b.data(), b.size(), rng, build);
    expected.next();
    EXPECT_TRUE(rng == expected) << name(build) << ": 128 draws";
  }
}

TEST(RbmSamplers, ClampedAndNanPreactivations) {
  // -a is clamped into [-87, 88]: a = -200 is 0 but for u < 6e-39 (never with 23-bit u), a = 200 is 1; NaN gives 0.
  for (SamplerBuild build : {SamplerBuild::portable, fastest_sampler_build()}) {
    Rng rng(9);
    std::vector<float> a(3000);
    for (std::size_t k = 0; k < a.size(); ++k)
      a[k] = k % 3 == 0 ? -200.0f : k % 3 == 1 ? 200.0f : std::numeric_limits<float>::quiet_NaN();
    bernoulli_from_preactivation(a.data(), a.size(), rng, build);
    for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k], k % 3 == 1 ? 1.0f : 0.0f) << name(build) << " " << k;
  }
}

TEST(RbmSamplers, LaneStreamsAreNotCopiesOfEachOther) {
  // Eight lanes seeded apart: within a call of 4096 normals, no two consecutive draws (different lanes) and no
  // draws eight apart (one lane's consecutive outputs) are equal, as any two of 4096 normals are not.
  Rng rng(77);
  std::vector<double> z(4096);
  standard_normals(rng, z.data(), z.size(), fastest_sampler_build());
  for (std::size_t k = 8; k < z.size(); ++k) {
    ASSERT_NE(z[k], z[k - 1]) << k;
    ASSERT_NE(z[k], z[k - 8]) << k;
  }
}

}  // namespace
}  // namespace compctl::detail
