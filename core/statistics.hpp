#pragma once
/// Summary statistics for result tables: medians and quartiles the same way in every report.
#include <vector>

namespace compctl {

/// The q-quantile (0 <= q <= 1) by linear interpolation between order statistics (R's type 7, numpy's
/// default). NaN for an empty sample. Throws std::invalid_argument when q is outside [0, 1].
double quantile(std::vector<double> values, double q);
inline double median(std::vector<double> values) { return quantile(std::move(values), 0.5); }

}  // namespace compctl
