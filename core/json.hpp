#pragma once
/// JSON conversions shared by every saved state and result file. Doubles are written so that reading
/// them back gives the same bits (nlohmann prints the shortest round-trip form); infinities, which JSON
/// lacks, are written as the strings "inf" and "-inf".
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

namespace compctl {

/// A double as JSON: a number, or "inf" / "-inf" / "nan".
nlohmann::json double_to_json(double x);
/// Inverse of double_to_json. Throws StateError naming field on anything else.
double double_from_json(const nlohmann::json& j, const std::string& field);

nlohmann::json vector_to_json(const Eigen::VectorXd& v);
/// Throws StateError naming field when j is not an array of numbers (or of the infinity strings).
Eigen::VectorXd vector_from_json(const nlohmann::json& j, const std::string& field);

/// A matrix as an array of rows.
nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);
Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& field);

/// Writes text to path atomically: a temporary file next to it, flushed, then renamed over path, so an
/// interrupted write never leaves a half-written file or destroys the previous one. Throws
/// std::runtime_error naming the path.
void write_file_atomically(const std::string& path, const std::string& text);

/// Reads and parses a JSON file. Throws ConfigError naming the file (and the parser's position).
nlohmann::json read_json_file(const std::string& path);

}  // namespace compctl
