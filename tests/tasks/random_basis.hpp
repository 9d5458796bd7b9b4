#pragma once
/// random_basis(): a frozen basis for the function-fitting tests, without training one.
#include <compctl/core/rng.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <string>

namespace compctl::testing {

/// rows paper-size networks (b0, b1, ...), their weights and gains uniform in [-0.5, 0.5) drawn from seed.
inline CompositionalController random_basis(std::size_t rows, std::uint64_t seed) {
  CompositionalController c(4.0);
  Rng rng(seed);
  for (std::size_t k = 0; k < rows; ++k) {
    auto net = std::make_unique<RecurrentNetwork>();
    Eigen::VectorXd p(56);
    for (Eigen::Index i = 0; i < 56; ++i) p[i] = rng.uniform(-0.5, 0.5);
    net->set_parameters(p);
    Eigen::VectorXd g(static_cast<Eigen::Index>(k + 1));
    for (Eigen::Index s = 0; s < g.size(); ++s) g[s] = rng.uniform(-0.5, 0.5);
    c.add_task(std::move(net), g, "b" + std::to_string(k));
  }
  return c;
}

}  // namespace compctl::testing
