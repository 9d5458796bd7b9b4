#include "error.hpp"

#include <algorithm>
#include <sstream>

namespace compctl {

std::string value_text(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

std::string quoted_prefix(const std::string& text) {
  constexpr std::size_t kShown = 100;
  if (text.size() <= kShown + 30) return text;
  return text.substr(0, kShown) + "... (" + std::to_string(text.size()) + " characters)";
}

namespace {

// Levenshtein distance, one row at a time.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string did_you_mean(const std::string& given, const std::vector<std::string>& known) {
  if (given.size() > 200) return "";  // a long value is no misspelt name
  const std::size_t allowed = std::max<std::size_t>(2, given.size() / 3);
  const std::string* best = nullptr;
  std::size_t best_distance = allowed + 1;
  for (const std::string& name : known) {
    const std::size_t d = edit_distance(given, name);
    if (d < best_distance) {
      best = &name;
      best_distance = d;
    }
  }
  return best ? "; did you mean '" + *best + "'?" : "";
}

namespace {

// "'field' = value: why" (appended piece by piece: GCC 12 warns falsely about "'" + std::string).
std::string config_message(const std::string& field, const std::string& value, const std::string& why) {
  std::string text(1, '\'');
  text.append(field).append("' = ").append(value).append(": ").append(why);
  return text;
}

}  // namespace

ConfigError::ConfigError(std::string field, const std::string& value, std::string why)
    : std::invalid_argument(config_message(quoted_prefix(field), quoted_prefix(value), why)),
      field_(quoted_prefix(field)),
      value_(quoted_prefix(value)),
      why_(std::move(why)) {}

EvaluationError::EvaluationError(std::size_t index, const std::string& original_message)
    : std::runtime_error("evaluation of candidate " + std::to_string(index) + " failed: " + original_message),
      index_(index),
      original_(original_message) {}

std::string exception_message(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown exception";
  }
}

}  // namespace compctl
