#include "cmaes_parameters.hpp"

#include <cmath>
#include <stdexcept>

#include <compctl/core/fields.hpp>

namespace compctl {
namespace {

// Far beyond any useful population, but small enough that n * popsize samples stay allocatable.
constexpr int kMaxPopsize = 1000000;

const EnumNames<CmaesRestarts>& restarts_names() {
  static const EnumNames<CmaesRestarts> names{
      {"none", CmaesRestarts::none}, {"ipop", CmaesRestarts::ipop}, {"bipop", CmaesRestarts::bipop}};
  return names;
}

// A step beyond 1e100 overflows candidates and their fitness to inf (a sphere's is sigma^2 n): finite is not enough.
constexpr double kMaxSigma0 = 1e100;

Rule sigma0_rule() {
  return {[](double x) { return std::isfinite(x) && x > 0.0 && x <= kMaxSigma0; },
          "must be finite, > 0 and <= 1e100 (a larger step overflows every candidate and its fitness to inf)"};
}

}  // namespace

// The parameters' one field list (core/fields.hpp): JSON both ways, unknown keys, ranges.
template <typename V>
void visit(CmaesParameters& p, V&& v) {
  v("popsize", p.popsize, between(2, kMaxPopsize));
  v("mu", p.mu, at_least(1));
  v("sigma0", p.sigma0, sigma0_rule());
  v("active", p.active);
  v("separable", p.separable);
  v("restarts", p.restarts, restarts_names());
  v("max_restarts", p.max_restarts, between(0, 1000));
  v("incpopsize", p.incpopsize, between(1, 100));
  v("tolfun", p.tolfun, non_negative());
  v("tolx", p.tolx, non_negative());
  v("tolconditioncov", p.tolconditioncov, Rule{[](double x) { return x > 1.0; }, "must be > 1"});
  v("tolstagnation", p.tolstagnation, at_least(2));
  v("tolflatfitness", p.tolflatfitness, at_least(0));
}

std::string_view restarts_name(CmaesRestarts restarts) {
  switch (restarts) {
    case CmaesRestarts::none:
      return "none";
    case CmaesRestarts::ipop:
      return "ipop";
    case CmaesRestarts::bipop:
      return "bipop";
  }
  return "none";
}

CmaesParameters CmaesParameters::preset(std::string_view variant) {
  CmaesParameters p;
  if (variant == "cma-es") return p;
  if (variant == "cma-es-plain") {
    p.restarts = CmaesRestarts::none;
    return p;
  }
  if (variant == "bipop-cma-es") {
    p.restarts = CmaesRestarts::bipop;
    return p;
  }
  if (variant == "sep-cma-es") {
    p.separable = true;
    return p;
  }
  throw std::invalid_argument("CmaesParameters::preset: unknown variant '" + std::string(variant) + "'");
}

void CmaesParameters::validate(const std::string& owner) const {
  check_fields(*this, owner);
  if (mu && popsize)
    require(*mu <= *popsize, owner + ".mu", *mu, "must be <= popsize (" + std::to_string(*popsize) + ")");
}

CmaesParameters CmaesParameters::resolved(const SearchSpace& space, const std::string& owner) const {
  validate(owner);
  CmaesParameters r = *this;
  const double n = static_cast<double>(space.dimension());
  if (!r.popsize) r.popsize = 4 + static_cast<int>(std::floor(3.0 * std::log(n)));
  if (!r.mu) r.mu = *r.popsize / 2;
  if (!r.sigma0) {
    r.sigma0 = 0.25 * (space.init_upper - space.init_lower).mean();
    if (!sigma0_rule().ok(*r.sigma0))
      throw ConfigError(owner + ".sigma0", value_text(*r.sigma0),
                        "defaults to a quarter of the task's initial range (init_upper - init_lower), too wide here: "
                        "narrow the task's init_lower / init_upper, or set sigma0; " +
                            sigma0_rule().text);
  }
  if (!r.tolstagnation) {
    const double t = 100.0 + 100.0 * std::pow(n, 1.5) / *r.popsize;
    r.tolstagnation = t < 1e9 ? static_cast<int>(t) : 1000000000;
  }
  r.validate(owner);
  return r;
}

CmaesParameters CmaesParameters::from_json(const std::string& owner, const nlohmann::json& overrides,
                                           const CmaesParameters& defaults) {
  if (!overrides.is_object()) throw ConfigError(owner, overrides.dump(), "parameters must be a JSON object");
  CmaesParameters p = defaults;
  read_fields(overrides, owner, p);
  p.validate(owner);
  return p;
}

nlohmann::json CmaesParameters::to_json() const { return fields_to_json(*this); }

}  // namespace compctl
