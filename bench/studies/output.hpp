#pragma once
/// Writing a command's results: the output folder, files written atomically, and the build facts that
/// go next to every result so that a reader can tell how a figure was made.
#include <compctl/studies/format.hpp>
#include <nlohmann/json.hpp>
#include <string>

namespace compctl {

/// Creates dir (and parents). Throws ConfigError naming the field (the flag) and the folder when that fails or
/// it is a file.
void prepare_output_folder(const std::string& dir, const std::string& field = "--out");
/// Writes dir/name atomically (temporary file, then rename).
void write_output(const std::string& dir, const std::string& name, const std::string& text);
/// compctl version, compiler, flags that change bytes (native), Eigen version.
nlohmann::json build_info();

}  // namespace compctl
