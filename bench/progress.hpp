#pragma once
/// A progress line on standard error: rewritten in place a few times a second on a terminal, one line
/// every ten seconds otherwise (a log file should not fill with carriage returns).
#include <chrono>
#include <string>

namespace compctl::cli {

class Progress {
 public:
  explicit Progress(bool quiet);
  ~Progress();
  /// Shows text, unless a line was shown too recently.
  void update(const std::string& text);
  /// Shows text now, on a line of its own.
  void line(const std::string& text);

 private:
  bool quiet_;
  bool terminal_;
  bool dirty_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace compctl::cli
