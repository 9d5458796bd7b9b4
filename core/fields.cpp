#include "fields.hpp"

#include <unistd.h>

#include <cmath>
#include <limits>
#include <sstream>

namespace compctl {

Rule positive() {
  return {[](double x) { return std::isfinite(x) && x > 0.0; }, "must be finite and > 0"};
}

Rule non_negative() {
  return {[](double x) { return std::isfinite(x) && x >= 0.0; }, "must be finite and >= 0"};
}

Rule finite() {
  return {[](double x) { return std::isfinite(x); }, "must be finite"};
}

Rule between(double lo, double hi) {
  return {[lo, hi](double x) { return x >= lo && x <= hi; },
          "must be between " + value_text(lo) + " and " + value_text(hi)};
}

Rule at_least(double lo, std::string text) {
  if (text.empty()) text = "must be >= " + value_text(lo);
  return {[lo](double x) { return x >= lo; }, std::move(text)};
}

Rule open_interval(double lo, double hi, std::string text) {
  return {[lo, hi](double x) { return std::isfinite(x) && x > lo && x < hi; }, std::move(text)};
}

double physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page)
                               : std::numeric_limits<double>::infinity();
}

void require_memory(double bytes, const std::string& field, const std::string& value, const std::string& hint) {
  const double have = physical_memory_bytes();
  if (bytes <= have) return;
  const auto gb = [](double b) {
    std::ostringstream out;
    out.precision(3);
    out << b / 1e9 << " GB";
    return out.str();
  };
  throw ConfigError(field, value,
                    "needs about " + gb(bytes) + " of memory, more than this machine's " + gb(have) +
                        (hint.empty() ? "" : ": " + hint));
}

std::string setting_text(const nlohmann::json& value) {
  return value.is_number_float() ? value_text(value.get<double>()) : value.dump();
}

void reject_unknown_keys(const nlohmann::json& j, const std::string& owner, const std::vector<std::string>& known) {
  for (const auto& [key, value] : j.items()) {
    bool found = false;
    for (const std::string& k : known) found = found || k == key;
    if (found) continue;
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    // An empty owner: top-level keys, named as they are ("styles", not ".styles").
    throw ConfigError(owner.empty() ? key : owner + "." + key, value.dump(),
                      "unknown setting" + did_you_mean(key, known) + "; known: " + list);
  }
}

}  // namespace compctl
