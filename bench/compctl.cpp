// compctl: the command-line program of the compctl framework.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/optimizers/registry.hpp>

#include "commands.hpp"

#ifdef COMPCTL_HAVE_MPI
#include <compctl/core/mpi_evaluator.hpp>
#include <compctl/core/mpi_session.hpp>
#include <compctl/studies/units.hpp>
#include <compctl/tasks/registry.hpp>
#endif

namespace {

// SIGINT and SIGTERM ask the runs to stop at their next generation boundary (core/stop.hpp); SA_RESETHAND puts the
// default action back, so that a second signal ends the process at once.
void on_stop_signal(int signal) { compctl::request_stop(signal); }

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND | SA_RESTART;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

const char* signal_name() { return compctl::stop_signal() == SIGTERM ? "SIGTERM" : "SIGINT"; }
int stop_exit_code() { return 128 + (compctl::stop_signal() == SIGTERM ? SIGTERM : SIGINT); }

int run_command(int argc, char** argv) {
  CLI::App app{"compctl: parallel black-box optimisation and compositional neuro-controllers"};
  app.require_subcommand(1);
  compctl::cli::add_list_command(app);
  compctl::cli::add_optimize_command(app);
  compctl::cli::add_compare_command(app);
  compctl::cli::add_fit_command(app);
  compctl::cli::add_snake_command(app);
  compctl::cli::add_paper_command(app);
  compctl::cli::add_bbob_command(app);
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
  } catch (const compctl::Interrupted& e) {
    std::fprintf(stderr, "compctl: interrupted by %s: %s\n", signal_name(), e.what());
    return stop_exit_code();
  } catch (const compctl::EvaluationError& e) {
    std::fprintf(stderr, "compctl: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compctl: error: %s\n", e.what());
    return 1;
  }
  // A signal during work that has no generations to stop at (writing the figures, a --play replay): the command
  // finished, but the exit code still tells the caller (a script) that it was interrupted.
  if (compctl::stop_requested()) {
    std::fprintf(stderr, "compctl: interrupted by %s after the last generation: the results were written whole\n",
                 signal_name());
    return stop_exit_code();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  compctl::run_with_passive_openmp_wait(argv);
  compctl::register_builtin_optimizers();
  install_stop_handlers();
#ifdef COMPCTL_HAVE_MPI
  // Under mpiexec or srun, rank 0 runs the command and the other ranks serve its evaluations and the studies'
  // units (--evaluator mpi) until rank 0 is done, then exit with its exit code.
  if (compctl::MpiSession::launched_by_mpi()) {
    compctl::MpiSession session;
    if (session.rank() > 0)
      return compctl::serve_evaluations(session, compctl::task_from_description, compctl::run_study_unit);
    const int code = run_command(argc, argv);
    if (session.size() > 1 && !session.evaluators_created())
      std::fprintf(
          stderr,
          "compctl: note: launched on %d MPI ranks, but nothing used --evaluator mpi: ranks 1..%d stayed idle\n",
          session.size(), session.size() - 1);
    compctl::stop_evaluation_workers(session, code);
    return code;
  }
#endif
  return run_command(argc, argv);
}
