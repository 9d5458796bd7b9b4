#include "registry.hpp"

#include <mutex>

#include "cmaes.hpp"
#include "nlopt_optimizer.hpp"
#include "random_search.hpp"
#include "rbm_es.hpp"
#include "rbm_es_adaptive.hpp"

namespace compctl {

void register_builtin_optimizers() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Each optimiser's header offers a function returning its OptimizerInfo (or several, for families such
    // as NLopt's algorithms).
    register_optimizer(random_search_info());
    for (auto& info : cmaes_infos()) register_optimizer(std::move(info));
    for (auto& info : nlopt_optimizer_infos()) register_optimizer(std::move(info));
    register_optimizer(rbm_es_info());
    register_optimizer(rbm_es_scaled_info());
    register_optimizer(rbm_es_adaptive_info());
  });
}

}  // namespace compctl
