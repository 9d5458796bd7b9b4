#include "cmaes_parameters.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "parameters.hpp"

namespace compctl {
namespace {

// Far beyond any useful population, but small enough that n * popsize samples stay allocatable.
constexpr int kMaxPopsize = 1000000;

// nlohmann converts 2.5 to the int 2 and 1e10 to garbage without complaint; a parameter file with
// either is a mistake worth naming.
void read_int(const std::string& owner, const nlohmann::json& overrides, const char* field, int& target) {
  const auto it = overrides.find(field);
  if (it == overrides.end()) return;
  if (!it->is_number_integer()) throw ConfigError(owner + "." + field, it->dump(), "must be an integer");
  const auto value = it->get<std::int64_t>();
  if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max())
    throw ConfigError(owner + "." + field, it->dump(), "is out of range");
  target = static_cast<int>(value);
}

void read_optional_int(const std::string& owner, const nlohmann::json& overrides, const char* field,
                       std::optional<int>& target) {
  const auto it = overrides.find(field);
  if (it == overrides.end()) return;
  if (it->is_null()) {
    target.reset();
    return;
  }
  int value = 0;
  read_int(owner, overrides, field, value);
  target = value;
}

void read_optional_double(const std::string& owner, const nlohmann::json& overrides, const char* field,
                          std::optional<double>& target) {
  const auto it = overrides.find(field);
  if (it == overrides.end()) return;
  if (it->is_null()) {
    target.reset();
    return;
  }
  double value = 0.0;
  read_field(owner, overrides, field, value);
  target = value;
}

nlohmann::json optional_json(const std::optional<int>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }
nlohmann::json optional_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

}  // namespace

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
  if (popsize)
    require(*popsize >= 2 && *popsize <= kMaxPopsize, owner, "popsize", *popsize,
            "must be between 2 and " + std::to_string(kMaxPopsize));
  if (mu) {
    require(*mu >= 1, owner, "mu", *mu, "must be >= 1");
    if (popsize) require(*mu <= *popsize, owner, "mu", *mu, "must be <= popsize (" + std::to_string(*popsize) + ")");
  }
  if (sigma0) require(std::isfinite(*sigma0) && *sigma0 > 0.0, owner, "sigma0", *sigma0, "must be finite and > 0");
  require(max_restarts >= 0 && max_restarts <= 1000, owner, "max_restarts", max_restarts, "must be between 0 and 1000");
  require(std::isfinite(incpopsize) && incpopsize >= 1.0 && incpopsize <= 100.0, owner, "incpopsize", incpopsize,
          "must be between 1 and 100");
  require(std::isfinite(tolfun) && tolfun >= 0.0, owner, "tolfun", tolfun, "must be finite and >= 0");
  require(std::isfinite(tolx) && tolx >= 0.0, owner, "tolx", tolx, "must be finite and >= 0");
  require(tolconditioncov > 1.0, owner, "tolconditioncov", tolconditioncov, "must be > 1");
  if (tolstagnation) require(*tolstagnation >= 2, owner, "tolstagnation", *tolstagnation, "must be >= 2");
  require(tolflatfitness >= 0, owner, "tolflatfitness", tolflatfitness, "must be >= 0");
}

CmaesParameters CmaesParameters::resolved(const SearchSpace& space, const std::string& owner) const {
  validate(owner);
  CmaesParameters r = *this;
  const double n = static_cast<double>(space.dimension());
  if (!r.popsize) r.popsize = 4 + static_cast<int>(std::floor(3.0 * std::log(n)));
  if (!r.mu) r.mu = *r.popsize / 2;
  if (!r.sigma0) r.sigma0 = 0.25 * (space.init_upper - space.init_lower).mean();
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
  reject_unknown_fields(owner, overrides,
                        {"popsize", "mu", "sigma0", "active", "separable", "restarts", "max_restarts", "incpopsize",
                         "tolfun", "tolx", "tolconditioncov", "tolstagnation", "tolflatfitness"});
  CmaesParameters p = defaults;
  read_optional_int(owner, overrides, "popsize", p.popsize);
  read_optional_int(owner, overrides, "mu", p.mu);
  read_optional_double(owner, overrides, "sigma0", p.sigma0);
  read_field(owner, overrides, "active", p.active);
  read_field(owner, overrides, "separable", p.separable);
  if (const auto it = overrides.find("restarts"); it != overrides.end()) {
    const std::string name = it->is_string() ? it->get<std::string>() : "";
    if (name == "none")
      p.restarts = CmaesRestarts::none;
    else if (name == "ipop")
      p.restarts = CmaesRestarts::ipop;
    else if (name == "bipop")
      p.restarts = CmaesRestarts::bipop;
    else
      throw ConfigError(owner + ".restarts", it->dump(), "must be \"none\", \"ipop\" or \"bipop\"");
  }
  read_int(owner, overrides, "max_restarts", p.max_restarts);
  read_field(owner, overrides, "incpopsize", p.incpopsize);
  read_field(owner, overrides, "tolfun", p.tolfun);
  read_field(owner, overrides, "tolx", p.tolx);
  read_field(owner, overrides, "tolconditioncov", p.tolconditioncov);
  read_optional_int(owner, overrides, "tolstagnation", p.tolstagnation);
  read_int(owner, overrides, "tolflatfitness", p.tolflatfitness);
  p.validate(owner);
  return p;
}

nlohmann::json CmaesParameters::to_json() const {
  return {{"popsize", optional_json(popsize)},
          {"mu", optional_json(mu)},
          {"sigma0", optional_json(sigma0)},
          {"active", active},
          {"separable", separable},
          {"restarts", std::string(restarts_name(restarts))},
          {"max_restarts", max_restarts},
          {"incpopsize", incpopsize},
          {"tolfun", tolfun},
          {"tolx", tolx},
          {"tolconditioncov", tolconditioncov},
          {"tolstagnation", optional_json(tolstagnation)},
          {"tolflatfitness", tolflatfitness}};
}

}  // namespace compctl
