#include <compctl/core/error.hpp>
#include <compctl/optimizers/random_search.hpp>
#include <compctl/optimizers/registry.hpp>

#include <gtest/gtest.h>

namespace compctl {
namespace {

TEST(Optimizer, SaveLoadContinuesExactly) {
  const SearchSpace space = SearchSpace::unbounded(4, -2, 2);
  RandomSearch a(space, {}, 11);
  a.tell(a.ask(), std::vector<double>(16, 1.0));
  const nlohmann::json state = nlohmann::json::parse(a.save_state().dump());
  RandomSearch b(space, {}, 999);
  b.load_state(state);
  EXPECT_EQ(b.evaluations(), 16u);
  const Population pa = a.ask(), pb = b.ask();
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_EQ(pa[i], pb[i]);
}

TEST(Optimizer, LoadRejectsForeignState) {
  RandomSearch a(SearchSpace::unbounded(4, -2, 2), {}, 1);
  nlohmann::json state = a.save_state();
  RandomSearch wrong_dim(SearchSpace::unbounded(5, -2, 2), {}, 1);
  EXPECT_THROW(wrong_dim.load_state(state), StateError);
  state["optimizer"] = "cma-es";
  EXPECT_THROW(a.load_state(state), StateError);
  EXPECT_THROW(a.load_state(nlohmann::json::object()), StateError);
}

TEST(Optimizer, TellChecksSizes) {
  RandomSearch a(SearchSpace::unbounded(2, -1, 1), {}, 1);
  Population pop = a.ask();
  EXPECT_THROW(a.tell(pop, {1.0}), std::invalid_argument);
  pop[0] = Eigen::Vector3d::Zero();
  EXPECT_THROW(a.tell(pop, std::vector<double>(pop.size(), 0.0)), std::invalid_argument);
}

TEST(Registry, UnknownOptimizerAndBadParametersNameTheField) {
  const SearchSpace space = SearchSpace::unbounded(2, -1, 1);
  try {
    make_optimizer("simulated-annealing", space, {}, 1);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "optimizer");
    EXPECT_EQ(e.value(), "'simulated-annealing'");
  }
  try {
    make_optimizer("random-search", space, {{"batch", 0}}, 1);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "random-search.batch");
    EXPECT_EQ(e.value(), "0");
  }
  EXPECT_THROW(make_optimizer("random-search", space, {{"bacth", 3}}, 1), ConfigError);
  EXPECT_THROW(make_optimizer("random-search", space, {{"batch", "many"}}, 1), ConfigError);
}

TEST(Registry, UserOptimizersCanBeRegistered) {
  register_optimizer({"test-user-optimizer", "for this test", [](const SearchSpace& s, const nlohmann::json&, std::uint64_t seed) {
                        return std::unique_ptr<Optimizer>(new RandomSearch(s, {.batch = 2}, seed));
                      }});
  EXPECT_EQ(make_optimizer("test-user-optimizer", SearchSpace::unbounded(2, -1, 1), {}, 1)->ask().size(), 2u);
  EXPECT_THROW(register_optimizer({"random-search", "dup", random_search_info().make}), std::invalid_argument);
}

}  // namespace
}  // namespace compctl
