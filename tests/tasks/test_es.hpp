#pragma once
/// A tiny (1+lambda)-ES for the learners' tests only, NOT in the product registry: register_test_es() registers
/// it as "test-es", so tests go through make_optimizer() as the product does (switching to "cma-es" is a rename).
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/optimizer.hpp>
#include <compctl/optimizers/registry.hpp>
#include <mutex>

namespace compctl::testing {

struct TestEsParameters {
  double sigma = 0.1;
  int lambda = 1;
  static TestEsParameters from_json(const nlohmann::json& j) {
    TestEsParameters p;
    read_fields(j, "test-es", p);
    check_fields(p, "test-es");
    return p;
  }
  nlohmann::json to_json() const { return fields_to_json(*this); }
};

template <typename V>
void visit(TestEsParameters& p, V&& v) {
  v("sigma", p.sigma, positive());
  v("lambda", p.lambda, at_least(1));
}

/// Generation 0 evaluates a uniform sample of the initial region (the parent); later ones lambda children
/// parent + sigma N(0, I), clipped to the hard bounds. The best child replaces the parent when no worse, and
/// sigma *= exp((success - 1/5) / sqrt(n + 1)) (the 1/5th success rule).
class TestEs final : public Optimizer {
 public:
  TestEs(SearchSpace space, TestEsParameters p, std::uint64_t seed)
      : Optimizer(std::move(space), seed), p_(p), sigma_(p.sigma) {}
  std::string name() const override { return "test-es"; }
  nlohmann::json parameters() const override { return p_.to_json(); }

 protected:
  Population do_ask() override {
    if (parent_.size() == 0) return {sample_initial_region()};
    Population children;
    for (int c = 0; c < p_.lambda; ++c) {
      Genotype x = parent_;
      for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += sigma_ * rng().normal();
      children.push_back(space().clip(x));
    }
    return children;
  }
  void do_tell(const Population& candidates, const std::vector<double>& fitness) override {
    if (parent_.size() == 0) {
      parent_ = candidates[0];
      parent_f_ = fitness[0];
      return;
    }
    std::size_t best = 0;
    for (std::size_t i = 1; i < fitness.size(); ++i)
      if (fitness[i] < fitness[best]) best = i;
    const bool success = fitness[best] <= parent_f_;
    if (success) {
      parent_ = candidates[best];
      parent_f_ = fitness[best];
    }
    sigma_ *= std::exp(((success ? 1.0 : 0.0) - 0.2) / std::sqrt(static_cast<double>(parent_.size()) + 1.0));
  }
  nlohmann::json do_save_state() const override {
    return {{"parent", vector_to_json(parent_)}, {"parent_f", double_to_json(parent_f_)}, {"sigma", sigma_}};
  }
  void do_load_state(const nlohmann::json& s) override {
    parent_ = vector_from_json(s.at("parent"), "parent");
    parent_f_ = double_from_json(s.at("parent_f"), "parent_f");
    sigma_ = s.at("sigma").get<double>();
  }

 private:
  TestEsParameters p_;
  double sigma_;
  Genotype parent_;
  double parent_f_ = 0.0;
};

inline void register_test_es() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_optimizer(
        {"test-es", "(1+lambda)-ES with the 1/5th rule, tests only",
         [](const SearchSpace& space, const nlohmann::json& p, std::uint64_t seed) -> std::unique_ptr<Optimizer> {
           return std::make_unique<TestEs>(space, TestEsParameters::from_json(p), seed);
         }});
  });
}

/// The optimiser (name, parameters) the learning tests train with: the product's CMA-ES without
/// restarts. Tests that rely on the ES's own behaviour (a first generation of one uniform sample of the
/// initial region) name "test-es" directly instead.
inline std::pair<std::string, nlohmann::json> learning_optimizer() {
  register_test_es();
  return {"cma-es-plain", {{"sigma0", 0.2}}};
}

}  // namespace compctl::testing
