#pragma once
/// The memory check of the RBM-ES family, before anything is allocated (as CMA-ES's): std::bad_alloc names nothing.
#include <Eigen/Core>
#include <compctl/core/fields.hpp>
#include <string>

namespace compctl::detail {

/// Throws ConfigError (require_memory) naming name.dimension, .hidden and .offspring when an RBM-ES of these sizes
/// cannot fit in memory: the RBM keeps about four visible x hidden matrices (weights, momentum, two gradients), a
/// generation about four offspring x (visible + hidden) (samples, chains, hidden states, noise).
inline void require_rbm_es_memory(Eigen::Index dimension, int hidden, int offspring, const std::string& name) {
  const double n = static_cast<double>(dimension), h = hidden, lambda = offspring;
  require_memory(8.0 * (4.0 * n * h + 4.0 * lambda * (n + h)),
                 name + ".dimension, " + name + ".hidden, " + name + ".offspring",
                 std::to_string(dimension) + ", " + std::to_string(hidden) + ", " + std::to_string(offspring),
                 "choose fewer hidden units or offspring");
}

}  // namespace compctl::detail
