#pragma once
/// Writing a command's results: the output folder, files written atomically, and the build facts that
/// go next to every result so that a reader can tell how a figure was made.
#include <compctl/core/json.hpp>
#include <compctl/studies/format.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace compctl {

/// The small file a command writes first ("running") and last ("complete", or "interrupted") in its results
/// folder, so that a reader tells a finished folder from one being written or cut short (docs/checkpoints.md).
constexpr const char* kStatusFile = "status.json";
/// The results so far of an interrupted command (compare: the finished runs); begin_results() removes it.
constexpr const char* kPartialFile = "partial.json";
/// prepare_output_folder(dir, field) (core/json.hpp), then DIR/status.json "running" (and an earlier run's
/// partial.json removed): call before any work.
void begin_results(const std::string& dir, const std::string& command, const std::string& field = "--out");
/// DIR/status.json with status "complete" or "interrupted": call after the last result file.
void end_results(const std::string& dir, const std::string& command, const std::string& status);
/// Writes dir/name atomically (temporary file, then rename).
void write_output(const std::string& dir, const std::string& name, const std::string& text);
/// compctl version, compiler, flags that change bytes (native), Eigen version.
nlohmann::json build_info();
/// callback(text) if the study was given that callback (each of a study's callbacks is optional).
void tell(const std::function<void(const std::string&)>& callback, const std::string& text);

}  // namespace compctl
