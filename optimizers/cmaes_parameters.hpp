#pragma once
/// CmaesParameters: the settings shared by every CMA-ES variant of compctl (cma-es, cma-es-plain,
/// bipop-cma-es, sep-cma-es). Defaults follow pycma (Hansen's reference implementation) unless noted.
#include <compctl/core/search_space.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace compctl {

/// How CMA-ES restarts after an internal stop criterion fires.
enum class CmaesRestarts {
  none,   ///< stop at the first internal stop
  ipop,   ///< restart with the population size multiplied by incpopsize each time (Auger & Hansen 2005)
  bipop,  ///< interleave large (IPOP) and small-population local runs by their budgets (Hansen 2009)
};

/// "none", "ipop", "bipop".
std::string_view restarts_name(CmaesRestarts restarts);

struct CmaesParameters {
  /// lambda, candidates per generation; default 4 + floor(3 ln n). With restarts, that of the first run.
  std::optional<int> popsize;
  /// Parents; default floor(lambda / 2). With restarts an explicit mu keeps its ratio mu / lambda.
  std::optional<int> mu;
  /// Initial step size; default 0.25 * the mean width of the initial region (2 for [-4, 4], the
  /// classic choice for test functions started uniformly in a box; pycma suggests 0.2 to 0.3 of it).
  std::optional<double> sigma0;
  /// Active covariance update with negative weights for the worst half (Hansen's 2016 tutorial, pycma).
  bool active = true;
  /// Separable (diagonal) covariance with learning rates scaled by (n + 2) / 3 (Ros & Hansen 2008): O(n)
  /// per candidate instead of O(n^2), for large dimensions.
  bool separable = false;
  CmaesRestarts restarts = CmaesRestarts::ipop;
  /// Restarts after the first run (for bipop: large-population restarts; small ones do not count).
  int max_restarts = 9;
  /// Population size factor per IPOP / large-BIPOP restart.
  double incpopsize = 2.0;
  /// Stop when the f-range of the generation and of the recent best values is below tolfun.
  double tolfun = 1e-11;
  /// Stop when every coordinate's sigma * max(|pc_i|, sqrt(C_ii)) is below tolx.
  double tolx = 1e-11;
  /// Stop when the condition number of C exceeds this.
  double tolconditioncov = 1e14;
  /// Stagnation window in generations; default int(100 + 100 n^1.5 / lambda) as in pycma.
  std::optional<int> tolstagnation;
  /// Consecutive flat-fitness generations (best equal to the ceil(lambda/4)-th) tolerated; then tolfun.
  int tolflatfitness = 1;

  /// The defaults of a registered variant: "cma-es" (IPOP restarts), "cma-es-plain" (none),
  /// "bipop-cma-es", "sep-cma-es" (separable, IPOP). Throws std::invalid_argument for another name.
  static CmaesParameters preset(std::string_view variant);

  /// Throws ConfigError "<owner>.<field>" naming the first bad field and its value.
  void validate(const std::string& owner) const;
  /// Fills the defaults that depend on the space (popsize, mu, sigma0, tolstagnation) and validates the
  /// result (e.g. mu <= popsize). Throws ConfigError as validate().
  CmaesParameters resolved(const SearchSpace& space, const std::string& owner) const;

  /// defaults with the overrides applied (unset optional fields may be given as null). Throws
  /// ConfigError for an unknown field, a wrong type or a bad value.
  static CmaesParameters from_json(const std::string& owner, const nlohmann::json& overrides,
                                   const CmaesParameters& defaults);
  /// Every field; unset optional ones as null (resolved() sets them all).
  nlohmann::json to_json() const;
};

}  // namespace compctl
