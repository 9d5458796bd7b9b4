// Uses the installed package: optimise the user's own Rosenbrock with every optimiser named on the command line.
#include <cstdio>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>

// f(x) = sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2, minimum 0 at (1, ..., 1).
class Rosenbrock : public compctl::Task {
 public:
  std::string name() const override { return "my-rosenbrock"; }
  compctl::SearchSpace search_space() const override { return compctl::SearchSpace::box(4, -5.0, 5.0); }
  double evaluate(const compctl::Genotype& x, const compctl::EvalContext&) const override {
    double f = 0.0;
    for (Eigen::Index i = 0; i + 1 < x.size(); ++i)
      f += 100.0 * (x[i + 1] - x[i] * x[i]) * (x[i + 1] - x[i] * x[i]) + (1.0 - x[i]) * (1.0 - x[i]);
    return f;
  }
  std::unique_ptr<compctl::Task> clone() const override { return std::make_unique<Rosenbrock>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

int main(int argc, char** argv) {
  compctl::register_builtin_optimizers();
  const Rosenbrock task;
  compctl::OpenMpEvaluator evaluator(2);
  int failures = 0;
  for (int i = 1; i < argc; ++i) {
    auto optimizer = compctl::make_optimizer(argv[i], task.search_space(), {}, 1);
    compctl::RunOptions options;
    options.budget = {.max_evaluations = 40000, .target = 1e-6};
    const compctl::RunResult r = compctl::run(*optimizer, task, evaluator, options);
    std::printf("%-20s best %.3g after %llu evaluations\n", argv[i], r.best.fitness,
                static_cast<unsigned long long>(r.evaluations));
    failures += r.best.fitness > 1e-6;
  }
  return failures == 0 ? 0 : 1;
}
