#pragma once
/// What the tests of the compctl program (tests/bench/) share: running the real binary (COMPCTL_BINARY),
/// making a fresh folder for its output, reading the files it wrote.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace compctl_cli_test {

/// What a finished compctl process gave.
struct Outcome {
  int exit_code;       ///< -1 when it did not exit normally (killed by a signal)
  std::string output;  ///< stdout and stderr
};

/// Runs `COMPCTL_BINARY arguments` through the shell (arguments may hold quotes) and waits for it. environment:
/// assignments put before the program, e.g. "PATH=/nonexistent" (no gnuplot on the PATH).
inline Outcome compctl(const std::string& arguments, const std::string& environment = "") {
  const std::string command = environment + " " + std::string(COMPCTL_BINARY) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

/// TMPDIR/<prefix>_<name>_<pid>, removed if it exists (not created): the pid keeps test processes that run at
/// the same time apart, the prefix the test files.
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / (prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

/// The whole file, byte for byte ("" when it cannot be read).
inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The file parsed as JSON. Throws nlohmann::json::parse_error when it is not JSON (or cannot be read).
inline nlohmann::json read_json(const std::filesystem::path& path) { return nlohmann::json::parse(read_text(path)); }

/// The results without their wall times (every "seconds" and "seconds_median" member, wherever it is).
inline nlohmann::json without_timings(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("seconds");
    j.erase("seconds_median");
    for (auto& [key, value] : j.items()) value = without_timings(value);
  } else if (j.is_array()) {
    for (auto& value : j) value = without_timings(value);
  }
  return j;
}

}  // namespace compctl_cli_test
