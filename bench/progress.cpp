#include "progress.hpp"

#include <unistd.h>
#include <cstdio>

namespace compctl::cli {

Progress::Progress(bool quiet) : quiet_(quiet), terminal_(::isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() {
  if (dirty_) std::fputc('\n', stderr);
}

void Progress::update(const std::string& text) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const auto interval = terminal_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(10000);
  if (last_ != std::chrono::steady_clock::time_point{} && now - last_ < interval) return;
  last_ = now;
  if (terminal_) {
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
    dirty_ = true;
  } else {
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  std::fflush(stderr);
}

void Progress::line(const std::string& text) {
  if (quiet_) return;
  if (dirty_) std::fputc('\r', stderr);
  std::fprintf(stderr, "%s%s\n", terminal_ ? "\033[K" : "", text.c_str());
  std::fflush(stderr);
  dirty_ = false;
}

}  // namespace compctl::cli
