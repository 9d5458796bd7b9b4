#pragma once
/// Errors that compctl throws. Every message names what was wrong and the value that made it wrong.
#include <cstddef>
#include <stdexcept>
#include <string>

namespace compctl {

/// A number as an error message shows it: 17 significant digits, so the text reads back as exactly the value
/// given (a bound missed by 1e-17 is not shown as equal to it).
std::string value_text(double value);

/// A bad setting: an out-of-range parameter, an unknown name, a malformed file. The command line maps
/// it to exit code 2.
class ConfigError : public std::invalid_argument {
 public:
  /// field: dotted path of the setting ("cma-es.popsize"); value: what was given, as text; why: the rule.
  ConfigError(std::string field, std::string value, const std::string& why);
  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }

 private:
  std::string field_;
  std::string value_;
};

/// A candidate's evaluation threw. Carries the candidate's index in its batch and the original message.
class EvaluationError : public std::runtime_error {
 public:
  EvaluationError(std::size_t index, const std::string& original_message);
  std::size_t index() const { return index_; }
  const std::string& original_message() const { return original_; }

 private:
  std::size_t index_;
  std::string original_;
};

/// A saved state that cannot be loaded: wrong optimiser, wrong dimension, missing or corrupt fields.
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace compctl
