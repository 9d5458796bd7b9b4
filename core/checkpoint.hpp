#pragma once
/// Checkpoint: the whole state of one long command in DIR/checkpoint.json, rewritten atomically, so that a
/// killed command resumes and ends with the same results, bit for bit. Design: docs/checkpoints.md.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace compctl {

class Checkpoint {
 public:
  /// 2: the file begins with a checksum of the rest ({"checksum":"fnv1a64:<16 hex digits>", ...).
  static constexpr int kVersion = 2;
  static constexpr const char* kFormat = "compctl.checkpoint";
  static constexpr const char* kFileName = "checkpoint.json";
  static constexpr const char* kLockName = "checkpoint.lock";

  /// Begins a new checkpoint in dir (created if needed); nothing is written until write(). Throws ConfigError
  /// ("checkpoint") when dir already holds a checkpoint file, whatever its content (resume it, or choose
  /// another folder), when dir cannot be created, when another process holds the folder, or every is 0.
  /// The object holds an exclusive lock on DIR/checkpoint.lock (flock) while it lives, so that two processes
  /// never write one checkpoint; the kernel releases it when the process dies, even by SIGKILL.
  static Checkpoint start(const std::string& dir, std::string command, nlohmann::json settings, nlohmann::json identity,
                          std::uint64_t every);
  /// Opens dir's checkpoint to go on from it. Throws ConfigError naming the file when it is missing, is not
  /// JSON (e.g. truncated), is not a compctl checkpoint, has another format version, fails its checksum
  /// (damaged), or belongs to another command, or another process holds the folder. The file is not changed.
  static Checkpoint open(const std::string& dir, const std::string& command);
  /// The file text of a checkpoint's JSON with its checksum (re)computed, as write() lays it out: for tests
  /// and tools that change a checkpoint on purpose.
  static std::string seal(nlohmann::json checkpoint);
  /// true when dir holds a checkpoint file (of any content).
  static bool exists(const std::string& dir);

  Checkpoint(Checkpoint&&) noexcept = default;
  Checkpoint& operator=(Checkpoint&&) noexcept = default;

  const std::string& folder() const { return dir_; }
  /// DIR/checkpoint.json.
  std::string file() const;
  const std::string& command() const { return command_; }
  const nlohmann::json& settings() const { return settings_; }
  const nlohmann::json& identity() const { return identity_; }
  /// The state open() read; null after start().
  const nlohmann::json& state() const { return state_; }
  std::uint64_t every() const { return every_; }
  /// Changes the interval of later writes (it does not change results). Throws ConfigError when 0.
  void set_every(std::uint64_t every);
  /// Replaces the settings later writes record: for a resume that changed settings which do not change
  /// results (the output folder, the thread count); the identity stays.
  void set_settings(nlohmann::json settings) { settings_ = std::move(settings); }
  /// true when a write is due after `count` units: count is a positive multiple of every().
  bool due(std::uint64_t count) const { return count > 0 && count % every_ == 0; }

  /// Throws ConfigError ("checkpoint") naming the first setting (dotted path) where identity differs from the
  /// checkpoint's, with both values; when the checkpoint lacks a setting that identity records, ConfigError naming
  /// the file and the setting: written by an older compctl, it cannot be resumed.
  void check_identity(const nlohmann::json& identity) const;

  /// Calls read(state()); a StateError or JSON error it throws (missing field, wrong type, a state an
  /// optimiser rejects) becomes a ConfigError naming the file.
  void restore(const std::function<void(const nlohmann::json& state)>& read) const;

  /// Removes the temporary files (checkpoint.json.tmp.PID) that a process killed in the middle of a write left in
  /// the folder; the checkpoint itself is never touched. Call on resume, once the checkpoint has been accepted.
  void remove_stale_temporaries() const;

  /// Replaces the file with this state, atomically. Thread-safe (writes are serialised). Throws
  /// std::runtime_error naming the file when it cannot be written.
  void write(const nlohmann::json& state);
  /// write() of a state given as JSON text (one value), for a command that keeps its parts serialised and
  /// joins them, rather than building and dumping the whole state every time. The text is not checked.
  void write_text(const std::string& state_text);

 private:
  Checkpoint() = default;

  std::string dir_;
  std::string command_;
  nlohmann::json settings_;
  nlohmann::json identity_;
  nlohmann::json state_;
  std::uint64_t every_ = 1;
  std::uint64_t writes_ = 0;
  std::unique_ptr<std::mutex> mutex_ = std::make_unique<std::mutex>();
  std::shared_ptr<const int> lock_;  // the locked file descriptor, closed (and so unlocked) with the last copy
};

/// Where two JSON values first differ: path is dotted ("budget.max_evaluations", "tasks[2].name"), a and b the
/// values there (null for a member missing on that side).
struct JsonDifference {
  std::string path;
  nlohmann::json a;
  nlohmann::json b;
  bool missing_a = false;  ///< a has no member (or element) there
  bool missing_b = false;  ///< b has no member (or element) there
};

/// The first place where a and b differ (object members in sorted key order, then array elements in order),
/// or nothing when they are equal.
std::optional<JsonDifference> first_difference(const nlohmann::json& a, const nlohmann::json& b);

}  // namespace compctl
