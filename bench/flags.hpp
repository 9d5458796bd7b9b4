#pragma once
/// Flags that mirror settings keys, declared with their types (--help shows INT, FLOAT, TEXT, JSON), laid over
/// the --config file so that flags and files share one reader and one set of error messages.
#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <vector>

#include "settings.hpp"

namespace compctl::cli {

/// How a flag's text becomes a settings value.
enum class FlagType {
  integer,  ///< INT: a JSON number (1e6 too); other text is kept and refused by the reader, naming the flag
  number,   ///< FLOAT: likewise
  text,     ///< TEXT: the text itself, whatever it looks like ("2024", "true")
  json,     ///< JSON: an object or array
};

class Flags {
 public:
  /// Adds --name (dashes) to command; its settings key is name with underscores.
  void add(CLI::App& command, const std::string& name, FlagType type, const std::string& help);
  /// A settings key without a flag of this kind (a boolean flag the command sets itself, e.g. paper's "full").
  void also_known(const std::string& key) { keys_.push_back(key); }
  /// Settings from the --config file (if given) with every given flag laid over it. Throws ConfigError for a key
  /// of the file that the command does not know.
  Settings settings() const;

 private:
  struct Flag {
    FlagType type;
    std::string text;
    CLI::Option* option = nullptr;
  };
  std::map<std::string, Flag> flags_;
  std::vector<std::string> keys_;  // in the order declared, for messages
  std::string config_;

  friend void add_config_flag(CLI::App& command, Flags& flags);
};

/// Adds --config FILE.json to command.
void add_config_flag(CLI::App& command, Flags& flags);

/// This process's command line (Linux: /proc/self/cmdline), each argument quoted where the shell would need it.
std::string this_command_line();

}  // namespace compctl::cli
