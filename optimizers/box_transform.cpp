#include "detail/box_transform.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace compctl {
namespace {

// pycma's default margin (margin_width2): a twentieth of the bound's magnitude, at least 1/20, and at
// most half the interval so that the two quadratic parts meet in the middle of a narrow box.
double margin(double bound, double width) { return std::min(width / 2.0, std::max(1.0, std::abs(bound)) / 20.0); }

}  // namespace

BoxTransform::BoxTransform(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper)
    : lower_(lower), upper_(upper), margin_lower_(lower.size()), margin_upper_(lower.size()) {
  if (lower.size() != upper.size()) throw std::invalid_argument("BoxTransform: lower and upper differ in size");
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    const double width = upper[i] - lower[i];
    margin_lower_[i] = std::isfinite(lower[i]) ? margin(lower[i], width) : 1.0;
    margin_upper_[i] = std::isfinite(upper[i]) ? margin(upper[i], width) : 1.0;
    if (std::isfinite(lower[i]) || std::isfinite(upper[i])) active_ = true;
  }
}

Eigen::VectorXd BoxTransform::to_box(const Eigen::VectorXd& x) const {
  if (!active_) return x;
  Eigen::VectorXd y = x;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const double lb = lower_[i], ub = upper_[i], al = margin_lower_[i], au = margin_upper_[i];
    const bool has_lb = std::isfinite(lb), has_ub = std::isfinite(ub);
    if (!has_lb && !has_ub) continue;
    double v = y[i];
    if (!std::isfinite(v)) {
      // A non-finite genotype has no period to reduce by; the nearest bound is the sanest answer.
      if (std::isnan(v))
        y[i] = has_lb ? lb : ub;
      else if (v > 0)
        y[i] = has_ub ? ub : v;
      else
        y[i] = has_lb ? lb : v;
      continue;
    }
    if (has_lb && has_ub) {
      const double half = (ub - lb) / 2.0;
      if (v < lb - 2.0 * al - half || v > ub + 2.0 * au + half) {
        const double period = 2.0 * (ub - lb + al + au);
        const double start = lb - 2.0 * al - half;
        v -= period * std::floor((v - start) / period);
      }
    }
    if (has_ub && v > ub + au) v -= 2.0 * (v - ub - au);
    if (has_lb && v < lb - al) v += 2.0 * (lb - al - v);
    if (has_lb && v < lb + al) {
      const double d = v - (lb - al);
      v = lb + d * d / 4.0 / al;
    } else if (has_ub && v > ub - au) {
      const double d = v - (ub + au);
      v = ub - d * d / 4.0 / au;
    }
    // Rounding in the period reduction can leave v an ulp outside; the contract is "inside the box".
    if (has_lb) v = std::max(v, lb);
    if (has_ub) v = std::min(v, ub);
    y[i] = v;
  }
  return y;
}

Eigen::VectorXd BoxTransform::from_box(const Eigen::VectorXd& y) const {
  if (!active_) return y;
  Eigen::VectorXd x = y;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double lb = lower_[i], ub = upper_[i], al = margin_lower_[i], au = margin_upper_[i];
    const bool has_lb = std::isfinite(lb), has_ub = std::isfinite(ub);
    double v = x[i];
    if (has_lb) v = std::max(v, lb);
    if (has_ub) v = std::min(v, ub);
    if (has_lb && v < lb + al)
      v = (lb - al) + 2.0 * std::sqrt(al * (v - lb));
    else if (has_ub && v > ub - au)
      v = (ub + au) - 2.0 * std::sqrt(au * (ub - v));
    x[i] = v;
  }
  return x;
}

}  // namespace compctl
