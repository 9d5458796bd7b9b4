#pragma once
/// What the fuzz targets share: the input as text split at its first line, and the rule that a reader refuses
/// bad input only with ConfigError or StateError (the program's exit 2); any other exception is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>
#include <utility>

#include <compctl/core/error.hpp>

namespace compctl::fuzz {

/// Set by the replay program: say which inputs were refused, and why (the fuzzers stay quiet).
inline bool report_refusals = false;

/// Runs read(); a ConfigError or StateError is a clean refusal, any other exception aborts (a finding).
template <class Read>
void expect_clean_refusal(Read&& read) {
  try {
    read();
  } catch (const ConfigError& e) {
    if (report_refusals) std::fprintf(stderr, "  refused: %s\n", e.what());
  } catch (const StateError& e) {
    if (report_refusals) std::fprintf(stderr, "  refused: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: a reader threw %s, not ConfigError or StateError: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
}

/// The input as text: its first line (the header that picks a reader) and the rest.
inline std::pair<std::string, std::string> split_first_line(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t end = text.find('\n');
  if (end == std::string::npos) return {text, std::string()};
  return {text.substr(0, end), text.substr(end + 1)};
}

}  // namespace compctl::fuzz
