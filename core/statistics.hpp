#pragma once
/// Summary statistics for result tables: medians and quartiles the same way in every report, two-sample tests
/// for censored times (epochs to a threshold, a miss censored at the epoch limit) and bootstrap intervals.
#include <cstdint>
#include <vector>

namespace compctl {

/// The q-quantile (0 <= q <= 1) by linear interpolation between order statistics (R's type 7, numpy's
/// default). NaN for an empty sample. Throws std::invalid_argument when q is outside [0, 1].
double quantile(std::vector<double> values, double q);
inline double median(std::vector<double> values) { return quantile(std::move(values), 0.5); }

/// One trial's time to an event (epochs to the threshold): observed = false for a miss, censored at time.
struct CensoredTime {
  double time = 0.0;
  bool observed = true;
};

/// A test's statistic and its two-sided p-value.
struct TestResult {
  double statistic = 0.0;
  double p_value = 1.0;
};

/// An estimate and its bootstrap percentile interval [lower, upper].
struct Interval {
  double estimate = 0.0;
  double lower = 0.0;
  double upper = 0.0;
};

/// Log-rank (Mantel-Cox) test of a against b: statistic (O_a - E_a)^2 / V summed over the event times
/// (hypergeometric variance, tied events allowed; a time censored at t is at risk at t), p-value from the
/// chi-square with 1 degree of freedom. No events at all: statistic 0, p = 1. Throws std::invalid_argument
/// for an empty sample.
TestResult log_rank_test(const std::vector<CensoredTime>& a, const std::vector<CensoredTime>& b);

/// Mann-Whitney U test of a against b with every miss ranked after every observed time (misses tied among
/// themselves): statistic U_a = #(a > b) + #(a = b) / 2, p-value from the normal approximation with tie
/// correction and continuity correction 0.5 (scipy's mannwhitneyu, method="asymptotic"); all values tied:
/// p = 1. Throws std::invalid_argument for an empty sample or a miss censored before an observed time.
TestResult mann_whitney_misses_last(const std::vector<CensoredTime>& a, const std::vector<CensoredTime>& b);

/// median(a) / median(b) and its bootstrap percentile interval at level (0.95: the 2.5 % and 97.5 %
/// quantiles of the ratio over resamples, a and b resampled independently with Rng(seed)). Throws
/// std::invalid_argument for an empty sample, a value <= 0 or a level outside (0, 1) or resamples < 1.
Interval median_ratio_interval(const std::vector<double>& a, const std::vector<double>& b, std::uint64_t seed,
                               int resamples = 10000, double level = 0.95);

/// median(values) and its bootstrap percentile interval at level, resampled with Rng(seed). Throws
/// std::invalid_argument for an empty sample, a level outside (0, 1) or resamples < 1.
Interval median_interval(const std::vector<double>& values, std::uint64_t seed, int resamples = 10000,
                         double level = 0.95);

}  // namespace compctl
