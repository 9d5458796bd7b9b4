// User story: "I have my own objective; optimise it with compctl's optimisers, in parallel."
// A Task needs a name, a search space, evaluate(), clone() and describe(); everything else has defaults.
#include <cmath>
#include <cstdio>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>

// Styblinski-Tang: multimodal, minimum -39.166 * n at x_i = -2.9035.
class StyblinskiTang : public compctl::Task {
 public:
  explicit StyblinskiTang(int n) : n_(n) {}
  std::string name() const override { return "styblinski-tang"; }
  compctl::SearchSpace search_space() const override { return compctl::SearchSpace::box(n_, -5.0, 5.0); }
  double evaluate(const compctl::Genotype& x, const compctl::EvalContext&) const override {
    double f = 0.0;
    for (double xi : x) f += 0.5 * (xi * xi * xi * xi - 16.0 * xi * xi + 5.0 * xi);
    return f;
  }
  // evaluate() reads nothing mutable, so one object may serve every thread.
  compctl::ThreadSafety thread_safety() const override { return compctl::ThreadSafety::constant; }
  std::unique_ptr<compctl::Task> clone() const override { return std::make_unique<StyblinskiTang>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}, {"dimension", n_}}; }

 private:
  int n_;
};

int main() {
  compctl::register_builtin_optimizers();
  const StyblinskiTang task(5);
  const std::uint64_t seed = 7;
  auto optimizer = compctl::make_optimizer("cma-es", task.search_space(), {}, seed);
  compctl::OpenMpEvaluator evaluator(2);
  compctl::RunOptions options;
  options.budget.max_evaluations = 20000;
  options.budget.target = -39.16599 * 5;
  const compctl::RunResult result = compctl::run(*optimizer, task, evaluator, options);
  std::printf("best %.6f after %llu evaluations (%s)\nx =", result.best.fitness,
              static_cast<unsigned long long>(result.evaluations),
              std::string(compctl::stop_message(result.stop_reason)).c_str());
  for (double xi : result.best.x) std::printf(" %.4f", xi);
  std::printf("\n");
  return result.best.fitness < -39.16 * 5 ? 0 : 1;
}
