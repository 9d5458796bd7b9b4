#pragma once
/// JSON conversions shared by every saved state and result file. Doubles are written so that reading
/// them back gives the same bits (nlohmann prints the shortest round-trip form); infinities, which JSON
/// lacks, are written as the strings "inf" and "-inf".
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace compctl {

/// A double as JSON: a number, or "inf" / "-inf" / "nan".
nlohmann::json double_to_json(double x);
/// Inverse of double_to_json. Throws StateError naming field on anything else.
double double_from_json(const nlohmann::json& j, const std::string& field);

/// A count: a JSON integer >= 0 (nlohmann's get<uint64_t> wraps -5 to 2^64 - 5). Throws StateError naming field.
std::uint64_t count_from_json(const nlohmann::json& j, const std::string& field);

nlohmann::json vector_to_json(const Eigen::VectorXd& v);
/// Throws StateError naming field when j is not an array of numbers (or of the infinity strings).
Eigen::VectorXd vector_from_json(const nlohmann::json& j, const std::string& field);

/// A matrix as an array of rows.
nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);
Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& field);

/// Writes text to path atomically: a temporary file next to it ("<path>.tmp.<pid>"), written, then renamed over
/// path, so an interrupted write never leaves a half-written file or destroys the previous one. Throws
/// std::runtime_error naming the path and the system's reason ("No space left on device"); the temporary file is
/// removed on every error.
void write_file_atomically(const std::string& path, const std::string& text);

/// The one check of an output folder, before any work: creates dir (and parents), writes, syncs and removes a
/// small probe file in it, and removes the temporary files of write_file_atomically() that dead processes left.
/// Throws ConfigError naming field (the flag), the folder and the system's reason ("Permission denied", "Not a
/// directory", "No space left on device").
void prepare_output_folder(const std::string& dir, const std::string& field = "--out");

/// Limits on what is read, so that no input exhausts the stack (dump(), comparison and destruction recurse
/// once per level) or the memory; real settings and checkpoints nest fewer than 20 levels.
constexpr int kMaxJsonDepth = 512;
constexpr std::size_t kMaxJsonFileBytes = std::size_t{256} << 20;

/// Parses text, the value of `field` (a flag, or "file" with value the quoted path). Throws ConfigError(field,
/// value, why) when text is not JSON, nests deeper than kMaxJsonDepth, gives one key twice in an object, or
/// holds a number beyond a double's range; why() says which.
nlohmann::json parse_json(const std::string& text, const std::string& field, const std::string& value);

/// The whole file, read in bounded pieces. Throws ConfigError(field, "'path'") when it cannot be opened or
/// holds more than kMaxJsonFileBytes (a device such as /dev/zero never ends).
std::string read_text_file(const std::string& path, const std::string& field);

/// Reads and parses a JSON file (read_text_file, parse_json). Throws ConfigError ("file" = 'path').
nlohmann::json read_json_file(const std::string& path);

}  // namespace compctl
