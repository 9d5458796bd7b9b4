#include "names.hpp"

#include <algorithm>

#include "error.hpp"

namespace compctl {

std::string indexed(std::string_view name, std::size_t i) {
  // Built piecewise: GCC 12 warns falsely (-Wrestrict) on name + "[" + std::to_string(i) + "]".
  std::string s(name);
  s += '[';
  s += std::to_string(i);
  s += ']';
  return s;
}

void require_distinct(const std::vector<std::string>& names, const std::string& field) {
  std::string joined;
  for (const auto& name : names) joined += (joined.empty() ? "" : ",") + name;
  for (auto it = names.begin(); it != names.end(); ++it)
    if (std::find(names.begin(), it, *it) != it)
      throw ConfigError(field, "'" + joined + "'", "names " + *it + " twice");
}

}  // namespace compctl
