#pragma once
/// compctl paper's checkpoints: the paper's checkpoint records the snake seeds done ("snake_done"; random search's
/// beside them: "snake_random_search_done") and the sensitivity table's finished units ("sensitivity"); each run of
/// experiment 1 keeps its checkpoint in DIR/<its folder> (fit, fit-strict, fit-random-search) and snake seed N in
/// DIR/snake-seed-N (random search's: DIR/snake-random-search-seed-N), as compctl fit and snake would.
#include <compctl/studies/paper.hpp>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "checkpointing.hpp"
#include "progress.hpp"
#include "snake_checkpoint.hpp"

namespace compctl::cli {

/// The checkpoint hooks of one paper run (none when the session is inactive).
class PaperCheckpointing {
 public:
  /// Begins or resumes the paper's checkpoint. Throws ConfigError when a fresh checkpoint folder holds a fit
  /// checkpoint already, or as CheckpointSession::begin() does. session and spec must outlive this.
  PaperCheckpointing(CheckpointSession& session, const PaperSpec& spec);

  /// paper_study()'s callbacks: progress lines, and the checkpoint of each part.
  PaperCallbacks callbacks(Progress& progress);

 private:
  void before_fit(const std::string& folder, FitSpec& fit, FitCallbacks& hooks, Progress& progress);
  void before_sensitivity(SensitivitySpec& table, SensitivityCallbacks& hooks, Progress& progress);
  void write_state();
  std::optional<nlohmann::json> before_snake(const std::string& folder, SnakeStudySpec& snake,
                                             SnakeStudyCallbacks& hooks, Progress& progress);
  void after_snake(const std::string& folder, const SnakeStudyResult& result);
  std::string part_dir(const std::string& name) const;
  bool open_part(const std::string& name, const std::string& command, std::uint64_t every,
                 const nlohmann::json& settings, std::set<std::string> free);
  std::optional<nlohmann::json> kept_run(const std::string& folder, const SnakeStudySpec& snake,
                                         Progress& progress) const;

  CheckpointSession& session_;
  const PaperSpec& spec_;
  std::map<std::string, std::set<std::uint64_t>> snake_done_;  // by folder (kSnakeFolder, kSnakeRandomSearchFolder)
  nlohmann::json sensitivity_;  // the table's state (SensitivityCallbacks::checkpoint); null before its first unit
  std::unique_ptr<CheckpointSession> part_;  // the checkpoint of the part under way
  std::optional<SnakeCheckpointing> snake_;
};

}  // namespace compctl::cli
