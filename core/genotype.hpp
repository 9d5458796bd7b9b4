#pragma once
/// Genotype: the vector of doubles an optimiser searches over. Decoding it (into a network, a CPG table)
/// is the task's job. A plain Eigen vector, so that optimisers can use Eigen expressions on it directly.
#include <Eigen/Core>
#include <vector>

namespace compctl {

using Genotype = Eigen::VectorXd;
using Population = std::vector<Genotype>;

}  // namespace compctl
