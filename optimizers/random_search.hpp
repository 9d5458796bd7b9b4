#pragma once
/// Random search: uniform samples of the initial region, a floor every other optimiser must beat.
#include <compctl/core/optimizer.hpp>

#include <compctl/core/optimizer_registry.hpp>

namespace compctl {

struct RandomSearchParameters {
  int batch = 16;  ///< candidates per generation
  void validate() const;
  static RandomSearchParameters from_json(const nlohmann::json& overrides);
  nlohmann::json to_json() const;
};

class RandomSearch final : public Optimizer {
 public:
  RandomSearch(SearchSpace space, RandomSearchParameters parameters, std::uint64_t seed);
  std::string name() const override { return "random-search"; }
  nlohmann::json parameters() const override { return parameters_.to_json(); }

 protected:
  Population do_ask() override;
  void do_tell(const Population&, const std::vector<double>&) override {}
  nlohmann::json do_save_state() const override { return nlohmann::json::object(); }
  void do_load_state(const nlohmann::json&) override {}

 private:
  RandomSearchParameters parameters_;
};

OptimizerInfo random_search_info();

}  // namespace compctl
