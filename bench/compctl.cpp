// compctl: the command-line program of the compctl framework.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include <compctl/core/error.hpp>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"compctl: parallel black-box optimisation and compositional neuro-controllers"};
  app.require_subcommand(1);
  compctl::cli::add_list_command(app);
  compctl::cli::add_optimize_command(app);
  compctl::cli::add_compare_command(app);
  compctl::cli::add_fit_command(app);
  compctl::cli::add_snake_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const compctl::ConfigError& e) {
    std::fprintf(stderr, "compctl: error: %s\n", e.what());
    return 2;
  } catch (const compctl::StateError& e) {
    std::fprintf(stderr, "compctl: error: %s\n", e.what());
    return 2;
  } catch (const compctl::EvaluationError& e) {
    std::fprintf(stderr, "compctl: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compctl: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
