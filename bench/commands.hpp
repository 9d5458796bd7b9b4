#pragma once
/// The subcommands of the compctl program, one function each that adds it to the application.
#include <CLI/CLI.hpp>

namespace compctl::cli {

void add_list_command(CLI::App& app);
void add_optimize_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_fit_command(CLI::App& app);
void add_snake_command(CLI::App& app);
void add_paper_command(CLI::App& app);
void add_bbob_command(CLI::App& app);

}  // namespace compctl::cli
