#include "statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "rng.hpp"

namespace compctl {
namespace {

void require_values(bool empty, const char* function, const char* sample) {
  if (empty) throw std::invalid_argument(std::string(function) + ": sample " + sample + " is empty");
}

void check_bootstrap(const char* function, int resamples, double level) {
  if (resamples < 1)
    throw std::invalid_argument(std::string(function) + ": resamples must be >= 1, got " + std::to_string(resamples));
  if (!(level > 0.0 && level < 1.0))
    throw std::invalid_argument(std::string(function) + ": level must be in (0, 1), got " + std::to_string(level));
}

// P(chi-square with 1 degree of freedom > x) = P(|Z| > sqrt(x)).
double chi_square_1_p(double x) { return std::erfc(std::sqrt(x / 2.0)); }

// n values drawn with replacement from values.
std::vector<double> resample(const std::vector<double>& values, Rng& rng) {
  std::vector<double> drawn(values.size());
  for (double& d : drawn) d = values[rng.below(values.size())];
  return drawn;
}

Interval percentile_interval(double estimate, const std::vector<double>& replicates, double level) {
  const double tail = (1.0 - level) / 2.0;
  return {estimate, quantile(replicates, tail), quantile(replicates, 1.0 - tail)};
}

}  // namespace

double quantile(std::vector<double> values, double q) {
  if (!(q >= 0.0 && q <= 1.0)) throw std::invalid_argument("quantile: q must be in [0, 1]");
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  const double fraction = position - static_cast<double>(below);
  return values[below] + fraction * (values[above] - values[below]);
}

TestResult log_rank_test(const std::vector<CensoredTime>& a, const std::vector<CensoredTime>& b) {
  require_values(a.empty(), "log_rank_test", "a");
  require_values(b.empty(), "log_rank_test", "b");
  std::vector<double> event_times;
  for (const auto* sample : {&a, &b})
    for (const auto& t : *sample)
      if (t.observed) event_times.push_back(t.time);
  std::sort(event_times.begin(), event_times.end());
  event_times.erase(std::unique(event_times.begin(), event_times.end()), event_times.end());

  double observed_minus_expected = 0.0;
  double variance = 0.0;
  for (const double time : event_times) {
    double at_risk_a = 0, at_risk_b = 0, events_a = 0, events_b = 0;
    for (const auto& t : a) {
      if (t.time >= time) ++at_risk_a;
      if (t.observed && t.time == time) ++events_a;
    }
    for (const auto& t : b) {
      if (t.time >= time) ++at_risk_b;
      if (t.observed && t.time == time) ++events_b;
    }
    const double at_risk = at_risk_a + at_risk_b;
    const double events = events_a + events_b;
    observed_minus_expected += events_a - events * at_risk_a / at_risk;
    // With one trial at risk the hypergeometric variance is 0 (and its formula 0/0).
    if (at_risk > 1.0)
      variance += events * (at_risk_a / at_risk) * (at_risk_b / at_risk) * (at_risk - events) / (at_risk - 1.0);
  }
  if (variance <= 0.0) return {0.0, 1.0};
  const double statistic = observed_minus_expected * observed_minus_expected / variance;
  return {statistic, chi_square_1_p(statistic)};
}

TestResult mann_whitney_misses_last(const std::vector<CensoredTime>& a, const std::vector<CensoredTime>& b) {
  require_values(a.empty(), "mann_whitney_misses_last", "a");
  require_values(b.empty(), "mann_whitney_misses_last", "b");
  // Ranking misses last is right only when no miss was censored before an observed time (a common limit).
  double latest_observed = -std::numeric_limits<double>::infinity();
  double earliest_miss = std::numeric_limits<double>::infinity();
  for (const auto* sample : {&a, &b})
    for (const auto& t : *sample) {
      if (t.observed)
        latest_observed = std::max(latest_observed, t.time);
      else
        earliest_miss = std::min(earliest_miss, t.time);
    }
  if (earliest_miss < latest_observed)
    throw std::invalid_argument("mann_whitney_misses_last: a miss censored at " + std::to_string(earliest_miss) +
                                " is before an observed time " + std::to_string(latest_observed) +
                                "; misses can be ranked last only when censored at a common limit");

  // Sort keys: a miss is +infinity, so that all misses tie after every observed time.
  struct Entry {
    double key;
    bool in_a;
  };
  std::vector<Entry> all;
  for (const auto& t : a) all.push_back({t.observed ? t.time : std::numeric_limits<double>::infinity(), true});
  for (const auto& t : b) all.push_back({t.observed ? t.time : std::numeric_limits<double>::infinity(), false});
  std::sort(all.begin(), all.end(), [](const Entry& x, const Entry& y) { return x.key < y.key; });

  const double n_a = static_cast<double>(a.size());
  const double n_b = static_cast<double>(b.size());
  const double n = n_a + n_b;
  double rank_sum_a = 0.0;
  double tie_term = 0.0;  // sum over tie groups of t^3 - t
  for (std::size_t first = 0; first < all.size();) {
    std::size_t last = first;
    while (last + 1 < all.size() && all[last + 1].key == all[first].key) ++last;
    const double mid_rank = (static_cast<double>(first + last) + 2.0) / 2.0;  // ranks first+1 .. last+1
    for (std::size_t i = first; i <= last; ++i)
      if (all[i].in_a) rank_sum_a += mid_rank;
    const double t = static_cast<double>(last - first + 1);
    tie_term += t * t * t - t;
    first = last + 1;
  }
  const double u_a = rank_sum_a - n_a * (n_a + 1.0) / 2.0;
  const double mean = n_a * n_b / 2.0;
  const double variance = n_a * n_b / 12.0 * ((n + 1.0) - tie_term / (n * (n - 1.0)));
  if (variance <= 0.0) return {u_a, 1.0};
  const double z = (std::abs(u_a - mean) - 0.5) / std::sqrt(variance);
  return {u_a, std::min(1.0, std::erfc(z / std::sqrt(2.0)))};
}

Interval median_ratio_interval(const std::vector<double>& a, const std::vector<double>& b, std::uint64_t seed,
                               int resamples, double level) {
  require_values(a.empty(), "median_ratio_interval", "a");
  require_values(b.empty(), "median_ratio_interval", "b");
  check_bootstrap("median_ratio_interval", resamples, level);
  for (const auto* sample : {&a, &b})
    for (const double v : *sample)
      if (!(v > 0.0))
        throw std::invalid_argument("median_ratio_interval: values must be > 0, got " + std::to_string(v));
  Rng rng(seed);
  std::vector<double> ratios(static_cast<std::size_t>(resamples));
  for (double& r : ratios) {
    const double median_a = median(resample(a, rng));
    r = median_a / median(resample(b, rng));
  }
  return percentile_interval(median(a) / median(b), ratios, level);
}

Interval median_interval(const std::vector<double>& values, std::uint64_t seed, int resamples, double level) {
  require_values(values.empty(), "median_interval", "values");
  check_bootstrap("median_interval", resamples, level);
  Rng rng(seed);
  std::vector<double> medians(static_cast<std::size_t>(resamples));
  for (double& m : medians) m = median(resample(values, rng));
  return percentile_interval(median(values), medians, level);
}

}  // namespace compctl
