#include <compctl/core/statistics.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace compctl {
namespace {

using ::testing::HasSubstr;

TEST(Statistics, QuantilesInterpolateLikeNumpy) {
  // numpy.percentile([7, 1, 3, 9], [0, 25, 50, 75, 100]) = [1, 2.5, 5, 7.5, 9]
  const std::vector<double> v{7, 1, 3, 9};
  EXPECT_EQ(quantile(v, 0.0), 1.0);
  EXPECT_EQ(quantile(v, 0.25), 2.5);
  EXPECT_EQ(median(v), 5.0);
  EXPECT_EQ(quantile(v, 0.75), 7.5);
  EXPECT_EQ(quantile(v, 1.0), 9.0);
  EXPECT_EQ(median({4}), 4.0);
  EXPECT_TRUE(std::isnan(median({})));
  EXPECT_THROW(quantile(v, 1.5), std::invalid_argument);
}

// Epochs to threshold: a reached trial, and a miss censored at the limit.
CensoredTime hit(double epochs) { return {epochs, true}; }
CensoredTime miss(double limit) { return {limit, false}; }

// The message of the std::invalid_argument that f throws ("" when it throws none).
template <typename F>
std::string invalid_argument_message(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------------------
// Log-rank test. Expected values worked out by hand (and the arithmetic re-done in exact fractions with
// Python's fractions module); p = P(chi2_1 > X) = erfc(sqrt(X / 2)), evaluated with Python's math.erfc.
// Cross-checked once: statsmodels 0.13 (Debian) statsmodels.duration.survfunc.survdiff gives the same X and p
// for the three small cases below to 1e-15.

TEST(LogRank, ThreeAgainstThreeWithATiedEventAndMissesAtTheLimit) {
  // a: 1, 2, 3 reached; b: 2 reached, two misses at the limit 4. Event times 1, 2, 3:
  //   t  n_a n_b  d_a d_b   E_a = d n_a / n    V = d (n_a/n)(n_b/n)(n-d)/(n-1)
  //   1   3   3    1   0    1 * 3/6 = 1/2      1 * 1/2 * 1/2 * 5/5 = 1/4
  //   2   2   3    1   1    2 * 2/5 = 4/5      2 * 2/5 * 3/5 * 3/4 = 9/25
  //   3   1   2    1   0    1 * 1/3 = 1/3      1 * 1/3 * 2/3 * 2/2 = 2/9
  // O_a = 3, E_a = 49/30, O_a - E_a = 41/30; V = 749/900; X = (41/30)^2 / (749/900) = 1681/749.
  const TestResult r = log_rank_test({hit(1), hit(2), hit(3)}, {hit(2), miss(4), miss(4)});
  EXPECT_NEAR(r.statistic, 1681.0 / 749.0, 1e-13);  // 2.2443257676902535
  EXPECT_NEAR(r.p_value, 0.1341053500268794, 1e-13);
}

TEST(LogRank, ThreeAgainstThreeWithAMissBetweenEvents) {
  // a: 1, 3 reached, a miss at 5; b: 2, 4, 6 reached. The miss at 5 is at risk at 4, not at 6:
  //   t  n_a n_b  d_a d_b   E_a    V
  //   1   3   3    1   0    1/2    1/4
  //   2   2   3    0   1    2/5    6/25
  //   3   2   2    1   0    1/2    1/4
  //   4   1   2    0   1    1/3    2/9
  //   6   0   1    0   1    0      0   (one trial at risk)
  // O_a = 2, E_a = 26/15, O_a - E_a = 4/15; V = 433/450; X = (16/225) / (433/450) = 32/433.
  const TestResult r = log_rank_test({hit(1), hit(3), miss(5)}, {hit(2), hit(4), hit(6)});
  EXPECT_NEAR(r.statistic, 32.0 / 433.0, 1e-14);  // 0.07390300230946882
  EXPECT_NEAR(r.p_value, 0.7857365379599128, 1e-13);
}

TEST(LogRank, IsSymmetricInItsSamples) {
  const std::vector<CensoredTime> a{hit(1), hit(2), hit(3)}, b{hit(2), miss(4), miss(4)};
  EXPECT_NEAR(log_rank_test(b, a).statistic, log_rank_test(a, b).statistic, 1e-13);
  EXPECT_NEAR(log_rank_test(b, a).p_value, log_rank_test(a, b).p_value, 1e-13);
}

TEST(LogRank, OneAgainstOne) {
  // t = 1: n_a = n_b = 1, d_a = 1: E_a = 1/2, V = 1/4; t = 2: one at risk, V = 0. X = (1/2)^2 / (1/4) = 1,
  // p = erfc(sqrt(1/2)) = 0.31731050786291404.
  const TestResult r = log_rank_test({hit(1)}, {hit(2)});
  EXPECT_NEAR(r.statistic, 1.0, 1e-15);
  EXPECT_NEAR(r.p_value, 0.31731050786291404, 1e-14);
}

TEST(LogRank, IdenticalSamplesGiveNoEvidence) {
  // At every event time n_a = n_b and d_a = d_b, so E_a = d / 2 = d_a: O_a - E_a = 0, X = 0, p = 1.
  const TestResult r = log_rank_test({hit(1), hit(2), miss(3)}, {hit(1), hit(2), miss(3)});
  EXPECT_EQ(r.statistic, 0.0);
  EXPECT_EQ(r.p_value, 1.0);
}

TEST(LogRank, AllMissedHasNoEventsAndNoEvidence) {
  const TestResult r = log_rank_test({miss(20000), miss(20000)}, {miss(20000)});
  EXPECT_EQ(r.statistic, 0.0);
  EXPECT_EQ(r.p_value, 1.0);
}

TEST(LogRank, AnEmptySampleIsAnError) {
  EXPECT_THAT(invalid_argument_message([] { log_rank_test({}, {hit(1)}); }),
              HasSubstr("log_rank_test: sample a is empty"));
  EXPECT_THAT(invalid_argument_message([] { log_rank_test({hit(1)}, {}); }),
              HasSubstr("log_rank_test: sample b is empty"));
}

// ---------------------------------------------------------------------------------------------------------
// Mann-Whitney U with misses ranked last. U_a counted by hand over the pairs (exact); mean n_a n_b / 2,
// variance n_a n_b / 12 * ((n + 1) - sum(t^3 - t) / (n (n - 1))), z = (|U_a - mean| - 0.5) / sd,
// p = erfc(z / sqrt 2), evaluated with Python's math; cross-checked once: scipy 1.10 (Debian)
// scipy.stats.mannwhitneyu(a, b, method="asymptotic"), misses given as inf, gives the same U and p to 1e-15.

TEST(MannWhitney, SeparatedSamples) {
  // a: 1, 2, 3; b: 4, 5, 6: no a beats any b, U_a = 0 (ranks 1 + 2 + 3 - 3*4/2 = 0).
  // mean 4.5, variance 9/12 * 7 = 5.25, z = (4.5 - 0.5) / sqrt(5.25) = 1.7457431218879391.
  const TestResult r = mann_whitney_misses_last({hit(1), hit(2), hit(3)}, {hit(4), hit(5), hit(6)});
  EXPECT_EQ(r.statistic, 0.0);
  EXPECT_NEAR(r.p_value, 0.0808555983700523, 1e-13);
}

TEST(MannWhitney, UnequalSizesWithoutTies) {
  // a: 3, 5, 8; b: 1, 4, 9, 10. Pairs a > b: 3 > 1; 5 > 1, 4; 8 > 1, 4: U_a = 5.
  // mean 6, variance 12/12 * 8 = 8, z = (1 - 0.5) / sqrt 8 = 0.17677669529663687.
  const TestResult r = mann_whitney_misses_last({hit(3), hit(5), hit(8)}, {hit(1), hit(4), hit(9), hit(10)});
  EXPECT_EQ(r.statistic, 5.0);
  EXPECT_NEAR(r.p_value, 0.8596837951986662, 1e-13);
  // U_b = n_a n_b - U_a = 7, the same p.
  const TestResult swapped = mann_whitney_misses_last({hit(1), hit(4), hit(9), hit(10)}, {hit(3), hit(5), hit(8)});
  EXPECT_EQ(swapped.statistic, 7.0);
  EXPECT_NEAR(swapped.p_value, r.p_value, 1e-15);
}

TEST(MannWhitney, MissesRankLastAndTieAmongThemselves) {
  // a: 10, 20, a miss; b: 15, two misses (limit 100). Order 10(a) 15(b) 20(a), then three tied misses at
  // ranks 4-6 (mid-rank 5). Pairs a > b: 10 none; 20 > 15; miss > 15 and ties two misses (2 * 1/2):
  // U_a = 0 + 1 + 2 = 3 (ranks 1 + 3 + 5 - 6 = 3). Ties: one group of 3, sum(t^3 - t) = 24;
  // variance 9/12 * (7 - 24/30) = 4.65, z = (1.5 - 0.5) / sqrt(4.65) = 0.46373889576016825.
  const TestResult r = mann_whitney_misses_last({hit(10), hit(20), miss(100)}, {miss(100), miss(100), hit(15)});
  EXPECT_EQ(r.statistic, 3.0);
  EXPECT_NEAR(r.p_value, 0.6428348264908043, 1e-13);
}

TEST(MannWhitney, TiesAmongObservedTimes) {
  // a: 1, 2, 2; b: 2, 3. Pairs: 1 none; each 2 ties b's 2: U_a = 1/2 + 1/2 = 1. Tie group {2, 2, 2}: 24;
  // variance 6/12 * (6 - 24/20) = 2.4, z = (2 - 0.5) / sqrt(2.4) = 0.9682458365518541.
  const TestResult r = mann_whitney_misses_last({hit(1), hit(2), hit(2)}, {hit(2), hit(3)});
  EXPECT_EQ(r.statistic, 1.0);
  EXPECT_NEAR(r.p_value, 0.33292160806556603, 1e-13);
}

TEST(MannWhitney, OneAgainstOne) {
  // U_a = 0, mean 1/2, variance 1/12 * 3 = 1/4: z = (1/2 - 1/2) / (1/2) = 0, p = 1.
  const TestResult r = mann_whitney_misses_last({hit(1)}, {hit(2)});
  EXPECT_EQ(r.statistic, 0.0);
  EXPECT_EQ(r.p_value, 1.0);
}

TEST(MannWhitney, IdenticalSamplesGiveNoEvidence) {
  // U_a = n_a n_b / 2 = 4.5 (every value ties its twin): |U_a - mean| - 0.5 < 0, p clipped to 1.
  const TestResult r = mann_whitney_misses_last({hit(5), hit(7), miss(9)}, {hit(5), hit(7), miss(9)});
  EXPECT_EQ(r.statistic, 4.5);
  EXPECT_EQ(r.p_value, 1.0);
}

TEST(MannWhitney, AllMissedIsOneTieWithNoEvidence) {
  // One tie group of n = 5: variance 6/12 * (6 - 120/20) = 0; U_a = 6 * 1/2 = 3.
  const TestResult r = mann_whitney_misses_last({miss(20000), miss(20000)}, {miss(20000), miss(20000), miss(20000)});
  EXPECT_EQ(r.statistic, 3.0);
  EXPECT_EQ(r.p_value, 1.0);
}

TEST(MannWhitney, RefusesEmptySamplesAndMissesCensoredBeforeAnEvent) {
  EXPECT_THAT(invalid_argument_message([] { mann_whitney_misses_last({}, {hit(1)}); }),
              HasSubstr("mann_whitney_misses_last: sample a is empty"));
  EXPECT_THAT(invalid_argument_message([] { mann_whitney_misses_last({hit(1)}, {}); }),
              HasSubstr("mann_whitney_misses_last: sample b is empty"));
  // A miss censored at 5 may have reached at 6: it cannot be ranked after the event at 8.
  EXPECT_THAT(invalid_argument_message([] {
                mann_whitney_misses_last({hit(1), miss(5)}, {hit(8)});
              }),
              HasSubstr("common limit"));
}

// ---------------------------------------------------------------------------------------------------------
// Bootstrap intervals.

TEST(Bootstrap, MedianIntervalMatchesTheExactBootstrapDistribution) {
  // Data 1..11. A resample's median is <= k when at least 6 of its 11 draws are <= k:
  // P = P(Binomial(11, k/11) >= 6), summed with Python's math.comb: k = 2: 0.0072, k = 3: 0.0512,
  // k = 8: 0.9488, k = 9: 0.9928. So the 2.5 % quantile of the medians is 3 and the 97.5 % quantile 9
  // (of 10000 resamples about 72 have median <= 2 and 512 median <= 3; the quantile sits at rank 250).
  std::vector<double> data;
  for (int i = 1; i <= 11; ++i) data.push_back(i);
  const Interval r = median_interval(data, 17);
  EXPECT_EQ(r.estimate, 6.0);
  EXPECT_EQ(r.lower, 3.0);
  EXPECT_EQ(r.upper, 9.0);
  // Two values: resample medians 1, 2, 3 with probability 1/4, 1/2, 1/4.
  const Interval two = median_interval({1, 3}, 5);
  EXPECT_EQ(two.estimate, 2.0);
  EXPECT_EQ(two.lower, 1.0);
  EXPECT_EQ(two.upper, 3.0);
}

TEST(Bootstrap, SameSeedSameIntervalBitForBit) {
  const std::vector<double> rewards{91.0, 84.5, 82.6, 77.1, 95.3, 60.2, 88.8};
  const Interval first = median_interval(rewards, 42, 999, 0.9);
  const Interval again = median_interval(rewards, 42, 999, 0.9);
  EXPECT_EQ(first.lower, again.lower);
  EXPECT_EQ(first.upper, again.upper);
  EXPECT_EQ(first.estimate, 84.5);
  EXPECT_LE(first.lower, first.estimate);
  EXPECT_GE(first.upper, first.estimate);
  const Interval ratio = median_ratio_interval(rewards, {10, 20, 30}, 42);
  const Interval ratio_again = median_ratio_interval(rewards, {10, 20, 30}, 42);
  EXPECT_EQ(ratio.lower, ratio_again.lower);
  EXPECT_EQ(ratio.upper, ratio_again.upper);
}

TEST(Bootstrap, SingleValuesAndConstantSamplesGiveAPointInterval) {
  const Interval one = median_interval({12630}, 1);
  EXPECT_EQ(one.estimate, 12630.0);
  EXPECT_EQ(one.lower, 12630.0);
  EXPECT_EQ(one.upper, 12630.0);
  // 297 / 243 whatever the resample.
  const Interval ratio = median_ratio_interval({297, 297, 297}, {243}, 1);
  EXPECT_EQ(ratio.estimate, 297.0 / 243.0);
  EXPECT_EQ(ratio.lower, 297.0 / 243.0);
  EXPECT_EQ(ratio.upper, 297.0 / 243.0);
}

TEST(Bootstrap, RatioOfMedians) {
  // a = {2, 6}: resample medians 2, 4, 6 with probability 1/4, 1/2, 1/4; b = {1}: the ratio is a's median.
  const Interval r = median_ratio_interval({2, 6}, {1}, 3);
  EXPECT_EQ(r.estimate, 4.0);
  EXPECT_EQ(r.lower, 2.0);
  EXPECT_EQ(r.upper, 6.0);
}

TEST(Bootstrap, BadInputIsAnError) {
  EXPECT_THAT(invalid_argument_message([] { median_interval({}, 1); }),
              HasSubstr("median_interval: sample values is empty"));
  EXPECT_THAT(invalid_argument_message([] { median_ratio_interval({}, {1}, 1); }),
              HasSubstr("median_ratio_interval: sample a is empty"));
  EXPECT_THAT(invalid_argument_message([] { median_ratio_interval({1}, {}, 1); }),
              HasSubstr("median_ratio_interval: sample b is empty"));
  EXPECT_THAT(invalid_argument_message([] { median_ratio_interval({1}, {0}, 1); }), HasSubstr("must be > 0"));
  EXPECT_THAT(invalid_argument_message([] { median_interval({1}, 1, 0); }), HasSubstr("resamples must be >= 1"));
  EXPECT_THAT(invalid_argument_message([] { median_interval({1}, 1, 10, 1.0); }), HasSubstr("level must be in (0, 1)"));
}

}  // namespace
}  // namespace compctl
