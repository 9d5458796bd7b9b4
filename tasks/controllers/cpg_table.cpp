#include "cpg_table.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <compctl/core/error.hpp>

namespace compctl {

CpgTable decode_cpg_table(const Eigen::Ref<const Eigen::VectorXd>& genes, const CpgTableRange& range) {
  const Eigen::Index size = genes.size();
  if (size == 0 || size % 2 != 0) {
    std::string message = "decode_cpg_table: ";
    message += std::to_string(size);
    message += " genes; expected 2 per joint (amplitudes, then offsets)";
    throw std::invalid_argument(message);
  }
  const Eigen::Index n = size / 2;
  CpgTable table;
  table.amplitudes.resize(static_cast<std::size_t>(n));
  table.offsets.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    const double a = genes[i];
    const double x = genes[n + i];
    if (std::isnan(a) || std::isnan(x)) {
      std::string message = "decode_cpg_table: gene ";
      message += std::to_string(std::isnan(a) ? i : n + i);
      message += " is NaN";
      throw std::invalid_argument(message);
    }
    table.amplitudes[static_cast<std::size_t>(i)] = range.amplitude_max / (1.0 + std::exp(-a));
    table.offsets[static_cast<std::size_t>(i)] = range.offset_max * std::tanh(x);
  }
  return table;
}

}  // namespace compctl
