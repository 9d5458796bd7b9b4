#pragma once
/// SearchSpace: where an optimiser may look (hard box bounds, possibly infinite) and where it starts
/// (a finite initial region inside them). The two are kept apart on purpose: for neural genotypes the
/// starting region matters as much as the optimiser, while hard bounds, if any, are wide.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "genotype.hpp"

namespace compctl {

struct SearchSpace {
  Eigen::VectorXd lower;       ///< hard lower bounds; -inf where unbounded
  Eigen::VectorXd upper;       ///< hard upper bounds; +inf where unbounded
  Eigen::VectorXd init_lower;  ///< initial region, finite, inside [lower, upper]
  Eigen::VectorXd init_upper;

  /// Unbounded space of dimension n starting in [lo, hi]^n.
  static SearchSpace unbounded(Eigen::Index n, double lo, double hi);
  /// Box [lo, hi]^n that is also the initial region.
  static SearchSpace box(Eigen::Index n, double lo, double hi);

  Eigen::Index dimension() const { return lower.size(); }
  /// True when every coordinate has finite hard bounds.
  bool bounded() const;
  /// True when some coordinate has a finite hard bound.
  bool has_bounds() const;
  /// x with every coordinate clipped into [lower, upper].
  Genotype clip(const Genotype& x) const;
  /// Throws ConfigError when sizes differ, a region is empty or not finite, or it leaves the bounds.
  void validate() const;

  nlohmann::json to_json() const;
  static SearchSpace from_json(const nlohmann::json& j);
};

}  // namespace compctl
