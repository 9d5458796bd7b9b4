#include "flags.hpp"

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

namespace compctl::cli {
namespace {

const char* type_name(FlagType type) {
  switch (type) {
    case FlagType::integer:
      return "INT";
    case FlagType::number:
      return "FLOAT";
    case FlagType::text:
      return "TEXT";
    case FlagType::json:
      break;
  }
  return "JSON";
}

// Text that is not valid UTF-8 could be neither quoted in a message nor written to a result file (JSON strings are
// UTF-8): refused at once, naming the flag, with the bad bytes shown as U+FFFD.
void require_utf8(const std::string& flag, const std::string& text) {
  try {
    (void)nlohmann::json(text).dump();
  } catch (const nlohmann::json::type_error&) {
    throw ConfigError(flag, nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                      "is not valid UTF-8");
  }
}

}  // namespace

void Flags::add(CLI::App& command, const std::string& name, FlagType type, const std::string& help) {
  std::string key = name;
  std::replace(key.begin(), key.end(), '-', '_');
  Flag& flag = flags_[key];
  flag.type = type;
  flag.option = command.add_option("--" + name, flag.text, help)->type_name(type_name(type));
  keys_.push_back(key);
}

void add_config_flag(CLI::App& command, Flags& flags) {
  command
      .add_option("--config", flags.config_,
                  "settings as a JSON object whose keys are the flags' names (dashes as underscores); flags "
                  "override the file")
      ->type_name("FILE");
}

Settings Flags::settings() const {
  Settings settings(config_);
  settings.reject_unknown(keys_);
  for (const auto& [key, flag] : flags_) {
    if (flag.option->count() == 0) continue;
    std::string name = key;
    std::replace(name.begin(), name.end(), '_', '-');
    require_utf8("--" + name, flag.text);
    if (flag.type == FlagType::text) {
      settings.set_flag(key, flag.text);
      continue;
    }
    // A number's text that is not JSON stays text, so that the reader names the flag and the value it refuses
    // ("must be an integer"); anything else parse_json refuses (too deep, a key twice, 1e999) names the flag.
    nlohmann::json value;
    try {
      value = parse_json(flag.text, "--" + name, flag.text);
    } catch (const ConfigError& e) {
      if (flag.type == FlagType::json || e.why().rfind("is not valid JSON", 0) != 0) throw;
      value = flag.text;
    }
    settings.set_flag(key, std::move(value));
  }
  return settings;
}

std::string this_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (all.empty()) return "compctl paper (command line not available)";
  std::string line;
  std::size_t start = 0;
  while (start < all.size()) {
    std::size_t end = all.find('\0', start);
    if (end == std::string::npos) end = all.size();
    const std::string arg = all.substr(start, end - start);
    const bool plain = !arg.empty() && arg.find_first_not_of(
                                           "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                           "0123456789-_./=:,+@%") == std::string::npos;
    if (!line.empty()) line += ' ';
    if (plain) {
      line += arg;
    } else {
      line += '\'';
      for (char c : arg) line += c == '\'' ? std::string("'\\''") : std::string(1, c);
      line += '\'';
    }
    start = end + 1;
  }
  return line;
}

}  // namespace compctl::cli
