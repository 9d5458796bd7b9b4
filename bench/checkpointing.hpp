#pragma once
/// The command-line side of checkpoints (core/checkpoint.hpp): the flags --checkpoint DIR, --resume DIR and
/// --checkpoint-every N, and the session that follows from them. Usage: docs/checkpoints.md.
#include <CLI/CLI.hpp>
#include <compctl/core/checkpoint.hpp>
#include <compctl/core/optimizer.hpp>
#include <compctl/core/run.hpp>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "settings.hpp"

namespace compctl::cli {

/// The values of the checkpoint flags.
struct CheckpointFlags {
  std::string checkpoint;  ///< --checkpoint DIR
  std::string resume;      ///< --resume DIR
  std::uint64_t every = 0;
  std::uint64_t default_every = 50;
  CLI::Option* every_option = nullptr;
  CLI::Option* checkpoint_option = nullptr;  ///< to tell --checkpoint '' from no --checkpoint
  CLI::Option* resume_option = nullptr;
};

/// Adds --checkpoint, --resume and --checkpoint-every (default default_every, counted in `unit`).
void add_checkpoint_flags(CLI::App& command, CheckpointFlags& flags, std::uint64_t default_every,
                          const std::string& unit);

class CheckpointSession {
 public:
  /// Without --checkpoint and --resume the session is inactive and settings() is `given`. With --checkpoint,
  /// throws ConfigError at once when the folder already holds a checkpoint. With --resume, opens the
  /// checkpoint (ConfigError naming the file when it is missing, corrupt or another command's) and runs
  /// with its settings, `given` laid over them. Throws ConfigError when --checkpoint and --resume name
  /// different folders, or --checkpoint-every comes without either.
  CheckpointSession(const CheckpointFlags& flags, std::string command, const Settings& given,
                    std::set<std::string> free);

  bool active() const { return checkpoint_.has_value() || !dir_.empty(); }
  bool resuming() const { return resuming_; }
  /// The checkpoint folder ("" when inactive).
  const std::string& folder() const { return dir_; }
  /// The settings to run with.
  const Settings& settings() const { return settings_; }

  /// Call once everything is resolved and validated, before any work or output. A fresh run begins its
  /// checkpoint (nothing is written yet); a resume checks that identity equals the checkpoint's, and throws
  /// ConfigError naming the first setting that differs (the given flag when one was given).
  void begin(const nlohmann::json& identity);

  /// The checkpoint (after begin(); active sessions only).
  Checkpoint& checkpoint() { return *checkpoint_; }
  /// true when a write is due after n units (false when inactive).
  bool due(std::uint64_t n) const { return checkpoint_ && checkpoint_->due(n); }
  /// Writes the whole state; nothing when inactive. Thread-safe.
  void write(const nlohmann::json& state);
  /// Checkpoint::write_text(); nothing when inactive. Thread-safe.
  void write_text(const std::string& state_text);
  /// DIR/checkpoint.json, or "" when inactive, for messages.
  std::string describe() const;

 private:
  std::string command_;
  std::string dir_;
  bool resuming_ = false;
  std::uint64_t every_ = 0;
  Settings given_;
  Settings settings_;
  std::set<std::string> free_;
  std::vector<std::string> changed_;  // given keys (not free) whose value differs from the checkpoint's
  std::optional<Checkpoint> checkpoint_;
};

/// An append-only file of text lines next to a checkpoint (DIR/history.jsonl: one generation record a line;
/// DIR/replay.jsonl: an optimiser's StateLog), so that a checkpoint write costs what is new and not the whole
/// log, which grows with every generation. The checkpoint records how many lines count and their checksum.
class AppendLog {
 public:
  AppendLog(const std::string& dir, const std::string& file_name);
  /// The first n lines, for a resume; lines after them (written after the checkpoint) are dropped from the
  /// file. Throws ConfigError naming the file when it holds fewer than n complete lines, or they do not match
  /// checksum (damaged; the file is then left as it is).
  std::vector<std::string> restore(std::size_t n, const std::string& checksum);
  /// Appends lines written() .. count - 1 (line(i) gives line i, without its newline) and flushes: call before
  /// writing the checkpoint that counts them. Throws std::runtime_error naming the file when it cannot be written.
  void append(std::size_t count, const std::function<std::string(std::size_t)>& line);
  std::size_t written() const { return written_; }
  /// FNV-1a of the lines so far, newlines included: "fnv1a64:<16 hex digits>".
  std::string checksum() const;
  std::string file() const { return path_; }

 private:
  std::string path_;
  std::size_t written_ = 0;
  std::uint64_t hash_;
  bool started_ = false;  // false until the first append() or restore(): the first append starts a new file
};

/// The state of a run under way: {"optimizer": its save_state(), "run": so_far.to_json()}.
nlohmann::json run_state_json(const RunResult& so_far, const Optimizer& optimizer);
/// Loads run_state_json() into optimizer (built with the same settings) and returns the run record to pass
/// as RunOptions::resume. Throws StateError or a JSON error on malformed content.
RunResult restore_run_state(const nlohmann::json& state, Optimizer& optimizer);

/// One run's checkpoint (optimize): the state without its history, the history in an AppendLog, and an
/// optimiser's StateLog (NLopt's replay) in another, so that a write costs the state, not everything so far.
class RunCheckpoint {
 public:
  explicit RunCheckpoint(CheckpointSession& session);
  /// Call once before the run. On resume: the finished run, or the run under way put into options.resume.
  std::optional<RunResult> restore(Optimizer& optimizer, RunOptions& options);
  /// Writes the state when due (done: always).
  void save(const RunResult& so_far, const Optimizer& optimizer, bool done);

 private:
  CheckpointSession& session_;
  std::optional<AppendLog> history_;
  std::optional<AppendLog> replay_;  // when the optimiser is a StateLog
};

}  // namespace compctl::cli
