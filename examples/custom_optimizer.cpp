// User story: "I wrote an optimiser; plug it into compctl so every command and comparison accepts it."
// Implement do_ask/do_tell/do_save_state/do_load_state, then register a factory under a name.
#include <cmath>
#include <cstdio>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/registry.hpp>

// A (1+1)-ES with the 1/5th success rule: one candidate per generation.
class OnePlusOne : public compctl::Optimizer {
 public:
  OnePlusOne(const compctl::SearchSpace& space, double sigma, std::uint64_t seed)
      : Optimizer(space, seed), sigma_(sigma), parent_(sample_initial_region()) {}
  std::string name() const override { return "one-plus-one"; }
  nlohmann::json parameters() const override { return {{"sigma0", sigma_}}; }

 protected:
  compctl::Population do_ask() override {
    compctl::Genotype child = parent_;
    for (double& xi : child) xi += sigma_ * rng().normal();  // rng(): the optimiser's own seeded stream
    return {space().clip(child)};
  }
  void do_tell(const compctl::Population& candidates, const std::vector<double>& fitness) override {
    const bool success = fitness[0] <= parent_fitness_;
    if (success) {
      parent_ = candidates[0];
      parent_fitness_ = fitness[0];
    }
    sigma_ *= success ? std::exp(0.8) : std::exp(-0.2);  // neutral at a 1/5 success rate
  }
  nlohmann::json do_save_state() const override {
    return {{"sigma", sigma_},
            {"parent", compctl::vector_to_json(parent_)},
            {"parent_fitness", compctl::double_to_json(parent_fitness_)}};
  }
  void do_load_state(const nlohmann::json& s) override {
    sigma_ = s.at("sigma").get<double>();
    parent_ = compctl::vector_from_json(s.at("parent"), "parent");
    parent_fitness_ = compctl::double_from_json(s.at("parent_fitness"), "parent_fitness");
  }

 private:
  double sigma_;
  compctl::Genotype parent_;
  double parent_fitness_ = INFINITY;
};

int main() {
  compctl::register_builtin_optimizers();
  compctl::register_optimizer({"one-plus-one", "(1+1)-ES with the 1/5th rule (example)",
                               [](const compctl::SearchSpace& space, const nlohmann::json& p, std::uint64_t seed) {
                                 return std::make_unique<OnePlusOne>(space, p.value("sigma0", 1.0), seed);
                               }});
  // From here on it is an optimiser like any other: by name, with any registered task.
  const auto task = compctl::make_task("sphere", {{"dimension", 10}});
  auto optimizer = compctl::make_optimizer("one-plus-one", task->search_space(), {}, 1);
  compctl::SerialEvaluator evaluator;
  compctl::RunOptions options;
  options.budget = {.max_evaluations = 20000, .target = 1e-8};
  const compctl::RunResult result = compctl::run(*optimizer, *task, evaluator, options);
  std::printf("one-plus-one on sphere 10-D: best %.3g after %llu evaluations\n", result.best.fitness,
              static_cast<unsigned long long>(result.evaluations));
  return result.best.fitness <= 1e-8 ? 0 : 1;
}
