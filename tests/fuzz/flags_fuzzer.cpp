// Fuzz target: the flag parser (bench/flags.*), as the optimisation commands use it. The input's lines are the
// arguments after the command's name ("--dim\n7\n--task-settings\n{...}"); the settings they give are then read
// as the commands read them (task, budget, optimiser parameters, lists of names).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "../../bench/flags.hpp"
#include "../../bench/problem.hpp"
#include "fuzz_support.hpp"

namespace {

void parse_and_read(const std::vector<std::string>& arguments) {
  using compctl::cli::FlagType;
  CLI::App command{"fuzz"};
  compctl::cli::Flags flags;
  compctl::cli::add_config_flag(command, flags);
  compctl::cli::add_problem_flags(command, flags);
  flags.add(command, "optimizer", FlagType::text, "");
  flags.add(command, "optimizers", FlagType::text, "");
  flags.add(command, "optimizer-params", FlagType::json, "");
  flags.add(command, "trials", FlagType::integer, "");
  flags.add(command, "checkpoint-every", FlagType::integer, "");
  std::vector<char*> argv{const_cast<char*>("fuzz")};
  for (const std::string& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  try {
    command.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError&) {
    return;  // the program's exit 2, with CLI11's message
  }
  const compctl::cli::Settings settings = flags.settings();
  const std::vector<std::string> optimizers = settings.names("optimizers", "cma-es");
  compctl::cli::optimizer_parameters(settings, optimizers.front(), optimizers.size() > 1);
  settings.integer("trials", 1, 1, 1000000);
  settings.integer("checkpoint_every", 50, 1, 1000000000);
  compctl::cli::resolve_budget(settings, 1000);
  compctl::cli::resolve_task(settings);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> arguments;
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    arguments.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  if (arguments.size() > 64) return 0;
  compctl::fuzz::expect_clean_refusal([&] { parse_and_read(arguments); });
  return 0;
}
