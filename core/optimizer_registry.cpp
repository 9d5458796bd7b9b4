#include "optimizer_registry.hpp"

#include "error.hpp"
#include "registry.hpp"

namespace compctl {
namespace {

Registry<OptimizerInfo>& registry() {
  // Never destroyed: optimisers may be looked up while other static objects are torn down.
  static auto* instance = new Registry<OptimizerInfo>(&OptimizerInfo::name, "register_optimizer", "an optimiser");
  return *instance;
}

}  // namespace

void register_optimizer(OptimizerInfo info) { registry().add(std::move(info)); }

std::vector<OptimizerInfo> registered_optimizers() { return registry().all(); }

std::unique_ptr<Optimizer> make_optimizer(const std::string& name, const SearchSpace& space,
                                          const nlohmann::json& parameters, std::uint64_t seed) {
  const std::optional<OptimizerInfo> info = registry().find(name);
  if (!info) {
    if (registry().all().empty())
      throw ConfigError("optimizer", "'" + name + "'",
                        "no optimiser is registered: call compctl::register_builtin_optimizers() first "
                        "(compctl/optimizers/registry.hpp)");
    throw ConfigError("optimizer", "'" + name + "'",
                      "unknown optimiser" + did_you_mean(name, registry().keys()) + "; `compctl list` shows them all");
  }
  if (!parameters.is_null() && !parameters.is_object())
    throw ConfigError(name, parameters.dump(), "optimiser parameters must be a JSON object");
  return info->make(space, parameters.is_null() ? nlohmann::json::object() : parameters, seed);
}

}  // namespace compctl
