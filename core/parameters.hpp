#pragma once
/// Reading optimiser parameters from JSON overrides with clear errors: every optimiser's parameters
/// struct uses these, so an unknown or ill-typed field is reported the same way everywhere.
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>

#include "error.hpp"

namespace compctl {

/// Throws ConfigError "<owner>.<field>" for a field of overrides that is not in known.
void reject_unknown_fields(const std::string& owner, const nlohmann::json& overrides,
                           std::initializer_list<const char*> known);

/// Sets target from overrides[field] when present. Throws ConfigError naming owner.field and the value
/// when it has the wrong type.
template <typename T>
void read_field(const std::string& owner, const nlohmann::json& overrides, const char* field, T& target) {
  const auto it = overrides.find(field);
  if (it == overrides.end()) return;
  try {
    target = it->template get<T>();
  } catch (const nlohmann::json::exception&) {
    throw ConfigError(owner + "." + field, it->dump(), "has the wrong type");
  }
}

/// ConfigError unless ok: "<owner>.<field>" = value: rule.
template <typename T>
void require(bool ok, const std::string& owner, const char* field, const T& value, const std::string& rule) {
  if (!ok) throw ConfigError(owner + "." + field, nlohmann::json(value).dump(), rule);
}

}  // namespace compctl
