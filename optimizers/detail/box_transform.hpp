#pragma once
/// BoxTransform: a smooth map from all of R^n onto box bounds, so that an optimiser that samples without
/// bounds (CMA-ES) only ever proposes feasible candidates. It is pycma's BoundTransform
/// (BoxConstraintsLinQuadTransformation) and libcmaes' piecewise-quadratic genotype/phenotype transform:
/// the identity in the inner part of each interval, quadratic within a margin of each finite bound, and
/// mirrored / periodic beyond, so that a bound itself is reached at a smooth minimum of the map and an
/// optimum on the boundary is found like an interior one.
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
