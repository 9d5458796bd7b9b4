#include "parameters.hpp"

#include <algorithm>
#include <cstring>

namespace compctl {

void reject_unknown_fields(const std::string& owner, const nlohmann::json& overrides,
                           std::initializer_list<const char*> known) {
  for (const auto& [key, value] : overrides.items()) {
    // Clang before 16 cannot capture a structured binding in a lambda, so the lambda sees a plain reference.
    const std::string& name = key;
    const bool ok = std::any_of(known.begin(), known.end(), [&](const char* k) { return name == k; });
    if (!ok) {
      std::string list;
      for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      throw ConfigError(owner + "." + key, value.dump(),
                        "unknown parameter" + did_you_mean(key, {known.begin(), known.end()}) + "; known: " + list);
    }
  }
}

}  // namespace compctl
