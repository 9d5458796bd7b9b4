#pragma once
/// BoxTransform: a smooth map from all of R^n onto box bounds (pycma's BoundTransform), so that CMA-ES only ever
/// proposes feasible candidates. The map: docs/cmaes.md.
#include <Eigen/Core>

namespace compctl {

class BoxTransform {
 public:
  /// Bounds may be infinite (that side is then left alone). Requires lower < upper coordinatewise (as
  /// SearchSpace::validate() checks); sizes must match.
  BoxTransform(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);

  /// True when some coordinate has a finite bound; otherwise both maps are the identity.
  bool active() const { return active_; }
  /// The point of the box that genotype x stands for; every coordinate lies in [lower, upper].
  Eigen::VectorXd to_box(const Eigen::VectorXd& x) const;
  /// A genotype that to_box() maps to y; y is clipped into the box first.
  Eigen::VectorXd from_box(const Eigen::VectorXd& y) const;

 private:
  Eigen::VectorXd lower_, upper_;
  Eigen::VectorXd margin_lower_, margin_upper_;  // pycma's al, au: the widths of the quadratic parts
  bool active_ = false;
};

}  // namespace compctl
