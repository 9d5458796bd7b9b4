#pragma once
/// The optimiser registry: every optimiser by name, so that the command line, comparisons and the incremental
/// learner accept any of them. compctl's own register with register_builtin_optimizers() (optimizers/registry.hpp);
/// research code adds its own with register_optimizer().
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optimizer.hpp"
#include "search_space.hpp"

namespace compctl {

/// Builds an optimiser for a search space from its parameters (a JSON object of overrides; missing
/// fields take their defaults) and a seed. Throws ConfigError naming a bad parameter.
using OptimizerFactory = std::function<std::unique_ptr<Optimizer>(
    const SearchSpace& space, const nlohmann::json& parameters, std::uint64_t seed)>;

struct OptimizerInfo {
  std::string name;     ///< "cma-es", "nlopt:LN_SBPLX"
  std::string summary;  ///< one line for `compctl list`
  OptimizerFactory make;
};

/// Adds an optimiser. Throws std::invalid_argument when the name is taken or empty.
void register_optimizer(OptimizerInfo info);
/// Every registered optimiser, sorted by name.
std::vector<OptimizerInfo> registered_optimizers();
/// Throws ConfigError ("optimizer" = name) when no optimiser has that name (and says so when none is registered).
std::unique_ptr<Optimizer> make_optimizer(const std::string& name, const SearchSpace& space,
                                          const nlohmann::json& parameters, std::uint64_t seed);

}  // namespace compctl
