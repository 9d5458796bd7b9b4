#include "search_space.hpp"

#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "error.hpp"
#include "json.hpp"

namespace compctl {

SearchSpace SearchSpace::unbounded(Eigen::Index n, double lo, double hi) {
  const double inf = std::numeric_limits<double>::infinity();
  return {Eigen::VectorXd::Constant(n, -inf), Eigen::VectorXd::Constant(n, inf), Eigen::VectorXd::Constant(n, lo),
          Eigen::VectorXd::Constant(n, hi)};
}

SearchSpace SearchSpace::box(Eigen::Index n, double lo, double hi) {
  return {Eigen::VectorXd::Constant(n, lo), Eigen::VectorXd::Constant(n, hi), Eigen::VectorXd::Constant(n, lo),
          Eigen::VectorXd::Constant(n, hi)};
}

bool SearchSpace::bounded() const { return lower.allFinite() && upper.allFinite(); }

bool SearchSpace::has_bounds() const {
  for (Eigen::Index i = 0; i < lower.size(); ++i)
    if (std::isfinite(lower[i]) || std::isfinite(upper[i])) return true;
  return false;
}

Genotype SearchSpace::clip(const Genotype& x) const { return x.cwiseMax(lower).cwiseMin(upper); }

void SearchSpace::validate() const {
  const Eigen::Index n = lower.size();
  if (n < 1) throw ConfigError("search_space.dimension", std::to_string(n), "must be at least 1");
  if (upper.size() != n || init_lower.size() != n || init_upper.size() != n)
    throw ConfigError("search_space", "sizes " + std::to_string(n) + "/" + std::to_string(upper.size()) + "/" +
                                          std::to_string(init_lower.size()) + "/" + std::to_string(init_upper.size()),
                      "lower, upper and the initial region must have the same dimension");
  for (Eigen::Index i = 0; i < n; ++i) {
    // Built piecewise: GCC 12 warns falsely (-Wrestrict) on "[" + std::to_string(i) + "]".
    std::string at = "[";
    at += std::to_string(i);
    at += ']';
    if (!(lower[i] < upper[i]))
      throw ConfigError("search_space.lower" + at, std::to_string(lower[i]), "must be below upper " + std::to_string(upper[i]));
    if (!std::isfinite(init_lower[i]) || !std::isfinite(init_upper[i]) || !(init_lower[i] < init_upper[i]))
      throw ConfigError("search_space.init_lower" + at, std::to_string(init_lower[i]),
                        "the initial region must be finite and non-empty (upper " + std::to_string(init_upper[i]) + ")");
    if (init_lower[i] < lower[i] || init_upper[i] > upper[i])
      throw ConfigError("search_space.init_lower" + at, std::to_string(init_lower[i]), "the initial region must lie within the bounds");
  }
}

nlohmann::json SearchSpace::to_json() const {
  return {{"lower", vector_to_json(lower)},
          {"upper", vector_to_json(upper)},
          {"init_lower", vector_to_json(init_lower)},
          {"init_upper", vector_to_json(init_upper)}};
}

SearchSpace SearchSpace::from_json(const nlohmann::json& j) {
  SearchSpace s{vector_from_json(j.at("lower"), "lower"), vector_from_json(j.at("upper"), "upper"),
                vector_from_json(j.at("init_lower"), "init_lower"), vector_from_json(j.at("init_upper"), "init_upper")};
  s.validate();
  return s;
}

}  // namespace compctl
