#include "flags.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace compctl::cli {

void Flags::add(CLI::App& command, const std::string& name, const std::string& help) {
  std::string key = name;
  std::replace(key.begin(), key.end(), '-', '_');
  options_[key] = command.add_option("--" + name, values_[key], help);
}

void add_config_flag(CLI::App& command, Flags& flags) {
  flags.config_option_ =
      command.add_option("--config", flags.config_, "settings as a JSON object whose keys are the flags' names (dashes as underscores); flags override the file");
}

Settings Flags::settings() const {
  Settings settings(config_);
  for (const auto& [key, option] : options_) {
    if (option->count() == 0) continue;
    const std::string& text = values_.at(key);
    nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (value.is_discarded()) value = text;
    settings.set_flag(key, value);
  }
  return settings;
}

}  // namespace compctl::cli
