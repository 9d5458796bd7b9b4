#include "random_search.hpp"

#include <compctl/core/fields.hpp>

namespace compctl {

template <typename V>
void visit(RandomSearchParameters& p, V&& v) {
  v("batch", p.batch, at_least(1));
}

void RandomSearchParameters::validate() const { check_fields(*this, "random-search"); }

RandomSearchParameters RandomSearchParameters::from_json(const nlohmann::json& overrides) {
  RandomSearchParameters p;
  read_fields(overrides, "random-search", p);
  p.validate();
  return p;
}

nlohmann::json RandomSearchParameters::to_json() const { return fields_to_json(*this); }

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
