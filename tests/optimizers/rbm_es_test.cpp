#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/rbm_es.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/test_functions.hpp>

#include "make_function.hpp"
#include "save_load_check.hpp"

namespace compctl {
namespace {

using test::make_function;

struct Case {
  const char* optimizer;
  TestFunctionKind kind;
  int dimension;
  double lo, hi;  // initial region
  bool box;       // the initial region is also the hard bound
  double target;
  std::uint64_t budget;
};

// Budgets: twice the largest number of evaluations to the target measured over seeds 1..31 (the seeds run
// here are 1..5). The targets are what the published algorithm reaches: its fixed visible variance (0.4, a
// standard deviation of 0.63 on every offspring) is in effect a fixed step size, so it does not converge to
// 1e-8; see the report. Measured maxima over 31 seeds: sphere-2 1e-4: 40032; sphere-5 0.05: 14184;
// rosenbrock-2 0.01: 20304; rosenbrock-5 5: 27090; rastrigin-2 in the box [-5.12, 5.12] 0.05: 15588.
// Scaled: sphere-2 in [-1, 1] 1e-4: 51948; rosenbrock-2 in [-2, 2] 0.01: 17550; rastrigin-2 box 0.5: 23544.
// The distributions have long tails (the medians are 3 to 10 times smaller).
const Case kCases[] = {
    {"rbm-es", TestFunctionKind::sphere, 2, -4, 4, false, 1e-4, 81000},
    {"rbm-es", TestFunctionKind::sphere, 5, -4, 4, false, 0.05, 29000},
    {"rbm-es", TestFunctionKind::rosenbrock, 2, -4, 4, false, 0.01, 41000},
    {"rbm-es", TestFunctionKind::rosenbrock, 5, -4, 4, false, 5.0, 55000},
    {"rbm-es", TestFunctionKind::rastrigin, 2, -5.12, 5.12, true, 0.05, 32000},
    {"rbm-es-scaled", TestFunctionKind::sphere, 2, -1, 1, false, 1e-4, 104000},
    {"rbm-es-scaled", TestFunctionKind::rosenbrock, 2, -2, 2, false, 0.01, 36000},
    {"rbm-es-scaled", TestFunctionKind::rastrigin, 2, -5.12, 5.12, true, 0.5, 48000},
};

// The two precisions of the RBM: each RBM-ES test below runs with both.
const nlohmann::json kPrecisions[] = {nlohmann::json::object(), {{"precision", "float"}}};

std::string precision_of(const nlohmann::json& params) { return params.value("precision", "double"); }

TEST(RbmEs, ReachesStatedTargetsWithinStatedBudgets) {
  // The budgets were measured in double; float's results differ run by run but must meet the same ones.
  for (const nlohmann::json& precision : kPrecisions)
    for (const Case& c : kCases) {
      const TestFunction task = make_function(c.kind, c.dimension, c.lo, c.hi, c.box);
      for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        auto optimizer = make_optimizer(c.optimizer, task.search_space(), precision, seed);
        SerialEvaluator evaluator;
        RunOptions options;
        options.budget.max_evaluations = c.budget;
        options.budget.target = c.target;
        options.record_history = false;
        const RunResult r = run(*optimizer, task, evaluator, options);
        EXPECT_EQ(r.stop_reason, StopReason::target_reached)
            << c.optimizer << " (" << precision_of(precision) << ") on " << task.name() << "-" << c.dimension
            << ", seed " << seed << ": best " << r.best.fitness << " > " << c.target << " after " << r.evaluations
            << " evaluations";
      }
    }
}

TEST(RbmEs, FirstPopulationIsUniformOverTheInitialRegion) {
  SearchSpace space = SearchSpace::unbounded(3, -2, 5);
  RbmEs es(space, {}, 4);
  const Population first = es.ask();
  ASSERT_EQ(first.size(), 9u);
  for (const Genotype& x : first) {
    EXPECT_TRUE((x.array() >= -2).all() && (x.array() < 5).all());
  }
  EXPECT_NE(first[0], first[1]);
  // T0 is the variance of the initial region, 7^2 / 12, and c starts at its centre.
  EXPECT_DOUBLE_EQ(es.noise()[0], 49.0 / 12.0);
  EXPECT_DOUBLE_EQ(es.rbm().visible_bias()[2], 1.5);
}

TEST(RbmEs, OffspringRespectTheHardBounds) {
  // The optimum of the sphere lies outside the box [1, 3]^4: samples pile against the bound, and none leaves.
  for (const char* bounds : {"clip", "reflect"}) {
    const TestFunction task = make_function(TestFunctionKind::sphere, 4, 1.0, 3.0, true);
    auto optimizer = make_optimizer("rbm-es", task.search_space(), {{"bounds", bounds}}, 3);
    for (int g = 0; g < 300; ++g) {
      const Population pop = optimizer->ask();
      std::vector<double> f;
      for (const Genotype& x : pop) {
        ASSERT_TRUE((x.array() >= 1.0).all() && (x.array() <= 3.0).all()) << bounds << ": " << x.transpose();
        f.push_back(TestFunction::value(TestFunctionKind::sphere, x));
      }
      optimizer->tell(pop, f);
    }
    // The box optimum is 4 at (1, 1, 1, 1); clipping puts offspring on the bound itself (measured 4.07 with
    // clip, 5.11 with reflect, which mirrors them away from it).
    if (std::string(bounds) == "clip") {
      EXPECT_LT(optimizer->best().fitness, 4.0 + 0.5);
    }
  }
}

TEST(RbmEs, SameSeedSameRunForSerialAndOpenMp) {
  for (const nlohmann::json& precision : kPrecisions)
    for (const char* name : {"rbm-es", "rbm-es-scaled"}) {
      const TestFunction task = make_function(TestFunctionKind::rosenbrock, 5, -4, 4, false);
      RunOptions options;
      options.budget.max_generations = 100;
      auto a = make_optimizer(name, task.search_space(), precision, 17);
      auto b = make_optimizer(name, task.search_space(), precision, 17);
      SerialEvaluator serial;
      OpenMpEvaluator threads(2);
      const RunResult ra = run(*a, task, serial, options);
      const RunResult rb = run(*b, task, threads, options);
      EXPECT_EQ(ra.to_json(false), rb.to_json(false)) << name << " " << precision_of(precision);
      EXPECT_EQ(a->save_state(), b->save_state()) << name << " " << precision_of(precision);
    }
}

TEST(RbmEs, SaveAndLoadMidRunContinuesBitForBit) {
  for (const nlohmann::json& precision : kPrecisions)
    for (const char* name : {"rbm-es", "rbm-es-scaled"}) {
      nlohmann::json params = {{"momentum", 0.9}, {"cd_updates", 2}};
      params.update(precision);
      test::expect_save_and_load_continue_bit_for_bit(name, params);
    }
}

TEST(RbmEs, LoadRejectsForeignStates) {
  const SearchSpace space = SearchSpace::unbounded(3, -1, 1);
  RbmEs paper(space, {}, 1);
  RbmEs scaled(space, {}, 1, RbmEsVariant::scaled);
  EXPECT_THROW(scaled.load_state(paper.save_state()), StateError);
  RbmEs other_hidden(space, {.hidden = 4}, 1);
  EXPECT_THROW(other_hidden.load_state(paper.save_state()), StateError);
  nlohmann::json broken = paper.save_state();
  broken["state"]["noise"] = nlohmann::json::array({1.0});
  EXPECT_THROW(paper.load_state(broken), StateError);
  // A float run's state into a double one and back.
  RbmEs single(space, {.precision = RbmPrecision::single_precision}, 1);
  EXPECT_THROW(paper.load_state(single.save_state()), StateError);
  EXPECT_THROW(single.load_state(paper.save_state()), StateError);
  EXPECT_THROW(single.rbm(), std::logic_error);
  EXPECT_NO_THROW(std::get<GaussianBernoulliRbmFloat>(single.model()));
}

TEST(RbmEs, InvalidParametersNameTheField) {
  const SearchSpace space = SearchSpace::unbounded(2, -1, 1);
  const std::pair<const char*, nlohmann::json> bad[] = {
      {"parents", 0},
      {"offspring", 2},
      {"hidden", 0},
      {"gibbs_steps", 0},
      {"variance", 0.0},
      {"variance", -1.0},
      {"learning_rate", 0.0},
      {"momentum", 1.0},
      {"noise_decay", 0.0},
      {"noise_decay", 1.5},
      {"initial_noise", -1.0},
      {"weight_init_sd", -0.1},
      {"chain_start", "mean"},
      {"cd_updates", -1},
      {"cd_steps", 0},
      {"visible_bias_init", "corner"},
      {"bounds", "wrap"},
      {"weight_decay", -1.0},
      {"max_gradient_norm", -1.0},
      {"precision", "half"},
      {"precision", 32},
      {"parents", "three"},
      {"parnets", 3},
  };
  for (const char* name : {"rbm-es", "rbm-es-scaled"}) {
    for (const auto& [field, value] : bad) {
      try {
        make_optimizer(name, space, {{field, value}}, 1);
        ADD_FAILURE() << name << "." << field << " = " << value.dump() << " was accepted";
      } catch (const ConfigError& e) {
        EXPECT_EQ(e.field(), std::string(name) + "." + field) << e.what();
      }
    }
  }
  // Offspring fewer than parents breaks comma selection; the message names offspring.
  try {
    make_optimizer("rbm-es", space, {{"parents", 5}, {"offspring", 4}}, 1);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "rbm-es.offspring");
    EXPECT_EQ(e.value(), "4");
  }
}

TEST(RbmEs, ResolvedParametersAreThePublishedOnes) {
  const nlohmann::json p = make_optimizer("rbm-es", SearchSpace::unbounded(2, -1, 1), {}, 1)->parameters();
  EXPECT_EQ(p["parents"], 3);
  EXPECT_EQ(p["offspring"], 9);
  EXPECT_EQ(p["variance"], 0.4);
  EXPECT_EQ(p["gibbs_steps"], 6);
  EXPECT_EQ(p["learning_rate"], 0.0005);
  EXPECT_EQ(p["momentum"], 0.8);
  EXPECT_EQ(p["noise_decay"], 0.99);
  EXPECT_EQ(p["hidden"], 10);
  EXPECT_TRUE(p["initial_noise"].is_null());
  // The default precision is not written (results and checkpoints read as before the option); float is.
  EXPECT_FALSE(p.contains("precision"));
  const nlohmann::json f =
      make_optimizer("rbm-es", SearchSpace::unbounded(2, -1, 1), {{"precision", "float"}}, 1)->parameters();
  EXPECT_EQ(f["precision"], "float");
}

TEST(RbmEs, ExplodingModelIsAnErrorNamingGenerationAndUpdate) {
  const TestFunction task = make_function(TestFunctionKind::sphere, 2, -1e200, 1e200, false);
  auto es = make_optimizer("rbm-es", task.search_space(), {{"learning_rate", 1e150}}, 1);
  try {
    for (int g = 0; g < 10; ++g) {
      const Population pop = es->ask();
      std::vector<double> f(pop.size(), 1.0);
      es->tell(pop, f);
    }
    FAIL() << "the RBM's weights overflowed silently";
  } catch (const RbmNumericalError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("rbm-es generation 1: gaussian-bernoulli-rbm: CD-1 update 1"), std::string::npos) << what;
    EXPECT_NE(what.find("non-finite"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace compctl
