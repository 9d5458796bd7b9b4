#include <compctl/core/rng.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

namespace compctl {
namespace {

TEST(Rng, SameSeedSameSequence) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next();
    EXPECT_EQ(x, b.next());
    EXPECT_NE(x, c.next());
  }
}

TEST(Rng, FillGivesTheWordsOfNext) {
  Rng a(42), b(42);
  std::uint64_t words[37];
  a.fill(words, 37);
  for (std::uint64_t w : words) EXPECT_EQ(w, b.next());
  EXPECT_EQ(a, b);
}

TEST(Rng, StreamsDependOnAllThreeCoordinates) {
  std::set<std::uint64_t> firsts;
  for (std::uint64_t g = 0; g < 10; ++g)
    for (std::uint64_t i = 0; i < 10; ++i) firsts.insert(Rng::stream(7, g, i).next());
  EXPECT_EQ(firsts.size(), 100u);
  EXPECT_NE(Rng::stream(7, 1, 2).next(), Rng::stream(7, 2, 1).next());
  EXPECT_EQ(Rng::stream(7, 1, 2).next(), Rng::stream(7, 1, 2).next());
}

TEST(Rng, UniformMomentsAndRange) {
  Rng rng(1);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  // Standard error of the mean is 0.29/sqrt(n) = 6.5e-4; 5 sigma.
  EXPECT_NEAR(mean, 0.5, 3.3e-3);
  EXPECT_NEAR(var, 1.0 / 12.0, 2e-3);
}

TEST(Rng, NormalMoments) {
  Rng rng(2);
  const int n = 200000;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = rng.normal();
    s1 += z;
    s2 += z * z;
    s3 += z * z * z;
    s4 += z * z * z * z;
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.012);      // se 1/sqrt(n) = 2.2e-3
  EXPECT_NEAR(s2 / n, 1.0, 0.016);      // se sqrt(2/n) = 3.2e-3
  EXPECT_NEAR(s3 / n, 0.0, 0.03);       // se sqrt(15/n) = 8.7e-3
  EXPECT_NEAR(s4 / n, 3.0, 0.12);       // se sqrt(96/n) = 2.2e-2
}

TEST(Rng, BelowIsUniformAndInRange) {
  Rng rng(3);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const auto k = rng.below(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);  // sd about 93
}

TEST(Rng, JsonRoundTripContinuesExactly) {
  Rng rng(9);
  rng.normal();  // leaves a spare normal in the state
  const nlohmann::json saved = rng.to_json();
  Rng restored = Rng::from_json(nlohmann::json::parse(saved.dump()));
  EXPECT_EQ(restored, rng);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(restored.normal(), rng.normal());
}

TEST(Rng, MalformedStateIsRejected) {
  EXPECT_THROW(Rng::from_json(nlohmann::json{{"xoshiro256ss", {1, 2}}}), std::runtime_error);
  EXPECT_THROW(Rng::from_json(nlohmann::json::object()), std::runtime_error);
}

}  // namespace
}  // namespace compctl
