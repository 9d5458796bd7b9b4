#pragma once
/// CpgTable: what a snake sub-controller is in the paper, a table of CPG attractor amplitudes R_i and offsets X_i,
/// one pair per joint, with no inputs; decode_cpg_table turns an optimiser's genes into one.
#include <Eigen/Core>
#include <numbers>
#include <vector>

namespace compctl {

/// Amplitudes and offsets (rad), head first, of equal length.
struct CpgTable {
  std::vector<double> amplitudes;
  std::vector<double> offsets;
  friend bool operator==(const CpgTable&, const CpgTable&) = default;
};

/// The ranges of the decoding.
struct CpgTableRange {
  double amplitude_max = std::numbers::pi / 4.0;  ///< R_max, rad (45 degrees)
  double offset_max = std::numbers::pi / 6.0;     ///< X_max, rad (30 degrees)

  /// Throws ConfigError naming the bad field ("table.amplitude_max") and its value.
  void validate() const;
};

/// The table that 2 n genes encode, amplitudes first: R_i = R_max * logistic(gene_i) (the paper's: amplitudes stay
/// positive), X_i = X_max * tanh(gene_{n + i}) (ours: bounded and odd, so a mirrored gene mirrors the gait). Throws
/// std::invalid_argument when the gene count is odd or zero or a gene is NaN (+-inf saturate as the functions do).
CpgTable decode_cpg_table(const Eigen::Ref<const Eigen::VectorXd>& genes, const CpgTableRange& range = {});

}  // namespace compctl
