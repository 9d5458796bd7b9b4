#pragma once
/// Flags that mirror settings keys: each flag's text is read as JSON when it parses (numbers, objects,
/// arrays) and as a string otherwise, then laid over the --config file, so that flags and files share
/// one reader and one set of error messages.
#include <CLI/CLI.hpp>
#include <map>
#include <string>

#include "settings.hpp"

namespace compctl::cli {

class Flags {
 public:
  /// Adds --name (dashes) to command; its settings key is name with underscores.
  void add(CLI::App& command, const std::string& name, const std::string& help);
  /// Settings from the --config file (if given) with every given flag laid over it.
  Settings settings() const;

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, CLI::Option*> options_;
  std::string config_;
  CLI::Option* config_option_ = nullptr;

  friend void add_config_flag(CLI::App& command, Flags& flags);
};

/// Adds --config FILE.json to command.
void add_config_flag(CLI::App& command, Flags& flags);

}  // namespace compctl::cli
