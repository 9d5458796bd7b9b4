#pragma once
/// The subcommands of the compctl program, one function each that adds it to the application.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace compctl::cli {

void add_list_command(CLI::App& app);
void add_optimize_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_fit_command(CLI::App& app);
void add_snake_command(CLI::App& app);
void add_paper_command(CLI::App& app);
void add_bbob_command(CLI::App& app);

class Flags;
/// The flags optimize and compare share: task, dimension, seed, threads, budget, output folder.
void add_problem_flags(CLI::App& command, Flags& flags);

class Settings;
struct CheckpointFlags;
/// `compctl fit` in-process: exactly what the command does with these settings (the --config file with the
/// flags laid over) and checkpoint flags; returns the fit.json it wrote. Throws what the command throws
/// (ConfigError, StateError, EvaluationError).
nlohmann::json run_fit(const Settings& given, const CheckpointFlags& checkpoint, bool quiet);
/// `compctl snake` in-process (training or --play); returns the snake.json training wrote, null for --play.
/// Throws what the command throws (ConfigError, StateError, EvaluationError).
nlohmann::json run_snake(const Settings& given, const CheckpointFlags& checkpoint, bool quiet);

}  // namespace compctl::cli
