#pragma once
/// Errors that compctl throws. Every message names what was wrong and the value that made it wrong.
#include <cstddef>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

namespace compctl {

/// A number as an error message shows it: 17 significant digits, so the text reads back as exactly the value
/// given (a bound missed by 1e-17 is not shown as equal to it).
std::string value_text(double value);

/// text cut to its first 100 characters with "... (N characters)" when longer: what an error message quotes of
/// a value, so that a 50 MB value is not repeated whole.
std::string quoted_prefix(const std::string& text);

/// "; did you mean 'x'?" for the known name closest to given (edit distance at most a third of its length, at
/// least 2), or "" when none is close: the one "did you mean" of every unknown-name error.
std::string did_you_mean(const std::string& given, const std::vector<std::string>& known);

/// The what() of the exception error holds, "unknown exception" for one that is not a std::exception: how the
/// evaluators pass on an exception caught on a thread or rank.
std::string exception_message(const std::exception_ptr& error);

/// A bad setting: an out-of-range parameter, an unknown name, a malformed file. The command line maps
/// it to exit code 2.
class ConfigError : public std::invalid_argument {
 public:
  /// field: dotted path of the setting ("cma-es.popsize"); value: what was given, as text; why: the rule. Field
  /// and value are cut by quoted_prefix().
  ConfigError(std::string field, const std::string& value, std::string why);
  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& why() const { return why_; }

 private:
  std::string field_;
  std::string value_;
  std::string why_;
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
