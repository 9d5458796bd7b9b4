#pragma once
/// Settings of one command: a JSON object read from --config FILE, with the flags given on the command
/// line laid over it (flags win), read back with errors that say where a bad value came from.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace compctl::cli {

class Settings {
 public:
  /// Reads config_path when it is not empty. Throws ConfigError naming the file when it cannot be read,
  /// is not JSON, or is not an object.
  explicit Settings(const std::string& config_path);

  /// Sets key from a flag (the key is the flag's name with '_' for '-').
  void set_flag(const std::string& key, nlohmann::json value);
  /// Throws ConfigError for a key of the file that no flag of the command knows.
  void reject_unknown(const std::vector<std::string>& known) const;

  bool has(const std::string& key) const { return values_.contains(key); }
  std::string text(const std::string& key, const std::string& fallback) const;
  /// The text, or none when key is absent.
  std::optional<std::string> text(const std::string& key) const;
  /// An integer in [min, max]. Throws ConfigError naming the source otherwise.
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t min, std::int64_t max) const;
  std::optional<double> number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  /// A JSON object (parameters of an optimiser or task); {} when absent.
  nlohmann::json object(const std::string& key) const;
  /// A comma-separated list, or a JSON array of strings.
  std::vector<std::string> list(const std::string& key, const std::string& fallback) const;
  /// A list of names, each at most once (a repeated optimiser, scenario or style would be run twice).
  std::vector<std::string> names(const std::string& key, const std::string& fallback) const;

  /// Throws ConfigError for the first of keys given; why says what it is for ("is for --play").
  void refuse(std::initializer_list<const char*> keys, const std::string& why) const;

  /// "--max-evals" or "FILE: max_evals": where a value came from, for messages.
  std::string source(const std::string& key) const;
  const nlohmann::json& values() const { return values_; }

 private:
  std::string path_;
  nlohmann::json values_ = nlohmann::json::object();
  std::set<std::string> from_flags_;
};

}  // namespace compctl::cli
