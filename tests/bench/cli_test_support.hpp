#pragma once
/// What the tests of tests/bench/ share: running the real binary (COMPCTL_BINARY), making a fresh folder for its
/// output, reading the files it wrote and comparing them without wall times.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

extern char** environ;

namespace compctl_cli_test {

/// What a finished compctl process gave.
struct Outcome {
  int exit_code;       ///< -1 when it did not exit normally (killed by a signal)
  std::string output;  ///< stdout and stderr
};

/// Runs `COMPCTL_BINARY arguments` through the shell (arguments may hold quotes) and waits for it. environment:
/// assignments put before the program, e.g. "PATH=/nonexistent" (no gnuplot on the PATH).
inline Outcome run_compctl(const std::string& arguments, const std::string& environment = "") {
  const std::string command = environment + " " + std::string(COMPCTL_BINARY) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

/// Starts `COMPCTL_BINARY arguments` in the background, its output in log, and returns its pid (-1 when it could
/// not start): exec replaces the shell, so the pid is compctl's own, for signals and waitpid().
inline pid_t start_compctl(const std::string& arguments, const std::string& log = "/dev/null") {
  const std::string command = "exec " + std::string(COMPCTL_BINARY) + " " + arguments + " >" + log + " 2>&1";
  const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) return -1;
  return pid;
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

/// A run.json without its wall times (its own and each history row's) and the evaluator's description (what
/// differs between runs on other thread counts or evaluators that must otherwise be equal).
inline nlohmann::json without_timings_and_evaluator(nlohmann::json j) {
  j.erase("seconds");
  j["settings"].erase("evaluator");
  for (auto& row : j["history"]) row.erase("seconds");
  return j;
}

/// The runs of a compare.json without their wall times.
inline nlohmann::json runs_without_timings(nlohmann::json j) {
  for (auto& run : j["runs"]) run.erase("seconds");
  return j["runs"];
}

/// A tiny snake training (18 episodes of 20 control steps per style, seed 5), quiet: add --out and the like.
inline const std::string kTinySnake =
    "snake --episodes 18 --snake '{\"episode\": {\"control_steps\": 20}}' --seed 5 --quiet";

}  // namespace compctl_cli_test
