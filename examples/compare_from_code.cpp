// User story: "I have my own objective; which of compctl's optimisers suits it?" The comparison study as one
// library call: three optimisers, the same trial seeds and budget, a summary per optimiser.
#include <cstdio>
#include <memory>

#include <compctl/core/evaluator.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/studies/compare.hpp>

// Styblinski-Tang: multimodal, minimum -39.16599 * n at x_i = -2.9035.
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
  std::unique_ptr<compctl::Task> clone() const override { return std::make_unique<StyblinskiTang>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}, {"dimension", n_}}; }
  std::optional<double> known_optimum() const override { return -39.16599 * n_; }

 private:
  int n_;
};

int main() {
  compctl::register_builtin_optimizers();
  compctl::CompareSpec spec;
  spec.family = std::make_shared<compctl::PlainTaskFamily>(std::make_unique<StyblinskiTang>(4));
  spec.optimizers = {"cma-es", "nlopt:GN_CRS2_LM", "random-search"};
  spec.trials = 5;
  spec.limits = compctl::Budget{};
  spec.limits->max_evaluations = 20000;
  spec.target = -39.16 * 4;  // success: within 0.006 x 4 of the optimum
  compctl::OpenMpEvaluator evaluator(2);
  const compctl::CompareResult result = compctl::compare(spec, evaluator);

  std::printf("%s\n%s", result.headline().c_str(), result.table().c_str());
  // The example promises what CMA-ES reaches on this function: every trial at the target.
  const compctl::CompareSummary& cmaes = result.summaries.at(0);
  return cmaes.successes == cmaes.trials ? 0 : 1;
}
