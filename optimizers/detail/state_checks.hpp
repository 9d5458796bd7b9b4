#pragma once
/// The checks every optimiser's load_state() makes of a saved state before taking any of it: a damaged file can
/// be valid JSON, so sizes, finiteness, signs and ranges are checked against what the update equations assume.
#include <Eigen/Core>
#include <cmath>
#include <compctl/core/error.hpp>
#include <string>

namespace compctl::state_checks {

/// Throws StateError "<owner>: saved '<field>' = <value>: <rule>" unless ok.
inline void require(bool ok, const std::string& owner, const std::string& field, const std::string& value,
                    const std::string& rule) {
  if (!ok) throw StateError(owner + ": saved '" + field + "' = " + value + ": " + rule);
}

/// Throws StateError naming field unless m is rows x cols (a vector: cols 1).
inline void require_shape(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols, const std::string& owner,
                          const std::string& field) {
  if (m.rows() != rows || m.cols() != cols)
    throw StateError(owner + ": saved '" + field + "' is " + std::to_string(m.rows()) + " x " +
                     std::to_string(m.cols()) + ", expected " + std::to_string(rows) + " x " + std::to_string(cols));
}

enum class Sign { any, non_negative, positive };

/// Throws StateError naming field, the first bad entry and its value unless every entry of m is finite and
/// of the sign asked.
inline void require_finite(const Eigen::MatrixXd& m, const std::string& owner, const std::string& field,
                           Sign sign = Sign::any) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      const double v = m(r, c);
      if (std::isfinite(v) && (sign == Sign::any || v > 0.0 || (sign == Sign::non_negative && v == 0.0))) continue;
      std::string at = field;  // field[r], or field[r][c] for a matrix (appended: GCC 12 misreads "[" + ...)
      at.append("[").append(std::to_string(r)).append("]");
      if (m.cols() > 1) at.append("[").append(std::to_string(c)).append("]");
      require(false, owner, at, value_text(v),
              sign == Sign::any        ? "must be finite"
              : sign == Sign::positive ? "must be finite and > 0"
                                       : "must be finite and >= 0");
    }
}

}  // namespace compctl::state_checks
