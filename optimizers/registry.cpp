#include "registry.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>

#include <compctl/core/error.hpp>

#include "cmaes.hpp"
#include "nlopt_optimizer.hpp"
#include "random_search.hpp"
#include "rbm_es.hpp"
#include "rbm_es_adaptive.hpp"

namespace compctl {
namespace {

// The optimisers that ship with compctl. Each optimiser's header offers a function returning its
// OptimizerInfo (or several, for families such as NLopt's algorithms).
std::vector<OptimizerInfo> builtin_optimizers() {
  std::vector<OptimizerInfo> all;
  all.push_back(random_search_info());
  for (auto& info : cmaes_infos()) all.push_back(std::move(info));
  for (auto& info : nlopt_optimizer_infos()) all.push_back(std::move(info));
  all.push_back(rbm_es_info());
  all.push_back(rbm_es_scaled_info());
  all.push_back(rbm_es_adaptive_info());
  return all;
}

struct Registry {
  std::mutex mutex;
  std::map<std::string, OptimizerInfo> by_name;
};

Registry& registry() {
  static Registry* instance = [] {
    auto* r = new Registry;
    for (auto& info : builtin_optimizers()) r->by_name.emplace(info.name, std::move(info));
    return r;
  }();
  return *instance;
}

}  // namespace

void register_optimizer(OptimizerInfo info) {
  if (info.name.empty() || !info.make) throw std::invalid_argument("register_optimizer: a name and a factory are required");
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  const std::string name = info.name;
  if (!r.by_name.emplace(name, std::move(info)).second)
    throw std::invalid_argument("register_optimizer: an optimiser named '" + name + "' exists already");
}

std::vector<OptimizerInfo> registered_optimizers() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<OptimizerInfo> all;
  for (const auto& [name, info] : r.by_name) all.push_back(info);
  return all;
}

std::unique_ptr<Optimizer> make_optimizer(const std::string& name, const SearchSpace& space,
                                          const nlohmann::json& parameters, std::uint64_t seed) {
  OptimizerFactory make;
  {
    Registry& r = registry();
    std::lock_guard lock(r.mutex);
    const auto it = r.by_name.find(name);
    if (it == r.by_name.end()) throw ConfigError("optimizer", "'" + name + "'", "unknown optimiser; `compctl list` shows them all");
    make = it->second.make;
  }
  if (!parameters.is_null() && !parameters.is_object())
    throw ConfigError(name, parameters.dump(), "optimiser parameters must be a JSON object");
  return make(space, parameters.is_null() ? nlohmann::json::object() : parameters, seed);
}

}  // namespace compctl
