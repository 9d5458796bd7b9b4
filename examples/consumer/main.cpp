// Uses the installed package: optimise Rosenbrock with every optimiser asked for on the command line.
#include <cstdio>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/registry.hpp>

int main(int argc, char** argv) {
  const auto task = compctl::make_task("rosenbrock", {{"dimension", 4}});
  compctl::OpenMpEvaluator evaluator(2);
  int failures = 0;
  for (int i = 1; i < argc; ++i) {
    auto optimizer = compctl::make_optimizer(argv[i], task->search_space(), {}, 1);
    compctl::RunOptions options;
    options.budget = {.max_evaluations = 40000, .target = 1e-6};
    const compctl::RunResult r = compctl::run(*optimizer, *task, evaluator, options);
    std::printf("%-20s best %.3g after %llu evaluations\n", argv[i], r.best.fitness,
                static_cast<unsigned long long>(r.evaluations));
    failures += r.best.fitness > 1e-6;
  }
  return failures == 0 ? 0 : 1;
}
