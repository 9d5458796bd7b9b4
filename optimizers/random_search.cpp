#include "random_search.hpp"

#include "parameters.hpp"

namespace compctl {

void RandomSearchParameters::validate() const { require(batch >= 1, "random-search", "batch", batch, "must be >= 1"); }

RandomSearchParameters RandomSearchParameters::from_json(const nlohmann::json& overrides) {
  reject_unknown_fields("random-search", overrides, {"batch"});
  RandomSearchParameters p;
  read_field("random-search", overrides, "batch", p.batch);
  p.validate();
  return p;
}

nlohmann::json RandomSearchParameters::to_json() const { return {{"batch", batch}}; }

RandomSearch::RandomSearch(SearchSpace space, RandomSearchParameters parameters, std::uint64_t seed)
    : Optimizer(std::move(space), seed), parameters_(parameters) {
  parameters_.validate();
}

Population RandomSearch::do_ask() {
  Population batch;
  for (int i = 0; i < parameters_.batch; ++i) batch.push_back(sample_initial_region());
  return batch;
}

OptimizerInfo random_search_info() {
  return {"random-search", "uniform samples of the initial region (a floor to beat)",
          [](const SearchSpace& space, const nlohmann::json& p, std::uint64_t seed) -> std::unique_ptr<Optimizer> {
            return std::make_unique<RandomSearch>(space, RandomSearchParameters::from_json(p), seed);
          }};
}

}  // namespace compctl
