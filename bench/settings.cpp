#include "settings.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/names.hpp>

namespace compctl::cli {

Settings::Settings(const std::string& config_path) : path_(config_path) {
  if (config_path.empty()) return;
  values_ = read_json_file(config_path);
  if (!values_.is_object()) throw ConfigError("file", "'" + config_path + "'", "must hold a JSON object of settings");
}

void Settings::set_flag(const std::string& key, nlohmann::json value) {
  values_[key] = std::move(value);
  from_flags_.insert(key);
}

void Settings::reject_unknown(const std::vector<std::string>& known) const {
  for (const auto& [key, value] : values_.items()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw ConfigError(source(key), value.dump(),
                        "unknown setting" + did_you_mean(key, known) + "; this command knows: " + list);
    }
  }
}

std::string Settings::source(const std::string& key) const {
  if (from_flags_.count(key) || path_.empty()) {
    std::string flag = key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    return "--" + flag;
  }
  return path_ + ": " + key;
}

std::string Settings::text(const std::string& key, const std::string& fallback) const {
  if (!has(key)) return fallback;
  const auto& v = values_.at(key);
  if (!v.is_string()) throw ConfigError(source(key), v.dump(), "must be a string");
  return v.get<std::string>();
}

std::int64_t Settings::integer(const std::string& key, std::int64_t fallback, std::int64_t min,
                               std::int64_t max) const {
  if (!has(key)) return fallback;
  const auto& v = values_.at(key);
  // 1e6 is accepted for a million evaluations, but 2.5 is not an integer. Each kind of number is compared
  // with the range in its own type, so that no cast is out of range (1e19 and 2^63 are no int64).
  const std::string range = "must be between " + std::to_string(min) + " and " + std::to_string(max);
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (max < 0 || u > static_cast<std::uint64_t>(max)) throw ConfigError(source(key), v.dump(), range);
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d) || d != std::floor(d)) throw ConfigError(source(key), v.dump(), "must be an integer");
    // Within [-2^63, 2^63) the cast below is exact; the range check follows in int64.
    if (d < -0x1p63 || d >= 0x1p63) throw ConfigError(source(key), v.dump(), range);
  }
  if (!v.is_number()) throw ConfigError(source(key), v.dump(), "must be an integer");
  const std::int64_t x = v.is_number_float() ? static_cast<std::int64_t>(v.get<double>()) : v.get<std::int64_t>();
  if (x < min || x > max) throw ConfigError(source(key), v.dump(), range);
  return x;
}

std::optional<std::string> Settings::text(const std::string& key) const {
  return has(key) ? std::optional<std::string>(text(key, "")) : std::nullopt;
}

void Settings::refuse(std::initializer_list<const char*> keys, const std::string& why) const {
  for (const char* key : keys)
    if (has(key)) throw ConfigError(source(key), values_.at(key).dump(), why);
}

std::optional<double> Settings::number(const std::string& key) const {
  if (!has(key) || values_.at(key).is_null()) return std::nullopt;
  const auto& v = values_.at(key);
  if (!v.is_number()) throw ConfigError(source(key), v.dump(), "must be a number");
  return v.get<double>();
}

double Settings::number(const std::string& key, double fallback) const { return number(key).value_or(fallback); }

nlohmann::json Settings::object(const std::string& key) const {
  if (!has(key)) return nlohmann::json::object();
  const auto& v = values_.at(key);
  if (!v.is_object()) throw ConfigError(source(key), v.dump(), "must be a JSON object");
  return v;
}

std::vector<std::string> Settings::list(const std::string& key, const std::string& fallback) const {
  std::vector<std::string> items;
  if (has(key) && values_.at(key).is_array()) {
    for (const auto& item : values_.at(key)) {
      if (!item.is_string()) throw ConfigError(source(key), values_.at(key).dump(), "must be a list of names");
      items.push_back(item.get<std::string>());
    }
    return items;
  }
  std::stringstream in(text(key, fallback));
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) items.push_back(item);
  if (items.empty()) throw ConfigError(source(key), "\"\"", "must name at least one item");
  return items;
}

std::vector<std::string> Settings::names(const std::string& key, const std::string& fallback) const {
  const std::vector<std::string> items = list(key, fallback);
  require_distinct(items, source(key));
  return items;
}

}  // namespace compctl::cli
