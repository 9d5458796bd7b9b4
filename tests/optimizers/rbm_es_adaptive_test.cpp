#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/rbm_es_adaptive.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/test_functions.hpp>

#include "make_function.hpp"
#include "save_load_check.hpp"

namespace compctl {
namespace {

using test::make_function;

RunResult run_to(const TestFunction& task, std::uint64_t seed, double target, std::uint64_t budget,
                 const nlohmann::json& params = nlohmann::json::object()) {
  auto optimizer = make_optimizer("rbm-es-adaptive", task.search_space(), params, seed);
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_evaluations = budget;
  options.budget.target = target;
  options.record_history = false;
  return run(*optimizer, task, evaluator, options);
}

// Unlike rbm-es, the adapted frame converges: 1e-8 on the unimodal functions. Budgets: twice the largest
// number of evaluations measured over seeds 1..11 (seeds 1..5 run here), measured maxima: sphere-5 1480,
// sphere-20 5976, ellipsoid-10 5620 (the ellipsoid's conditioning is learnt by the per-coordinate scales).
TEST(RbmEsAdaptive, ConvergesToHighPrecisionOnUnimodalFunctions) {
  struct Case {
    TestFunctionKind kind;
    int dimension;
    std::uint64_t budget;
  };
  const Case cases[] = {
      {TestFunctionKind::sphere, 5, 3000},
      {TestFunctionKind::sphere, 20, 12000},
      {TestFunctionKind::ellipsoid, 10, 11300},
  };
  for (const Case& c : cases) {
    const TestFunction task = make_function(c.kind, c.dimension, -4, 4, false);
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      const RunResult r = run_to(task, seed, 1e-8, c.budget);
      EXPECT_EQ(r.stop_reason, StopReason::target_reached)
          << task.name() << "-" << c.dimension << ", seed " << seed << ": best " << r.best.fitness << " after "
          << r.evaluations << " evaluations";
    }
  }
}

TEST(RbmEsAdaptive, StepSizeShrinksAndTheHiddenLayerStaysInformative) {
  const TestFunction task = make_function(TestFunctionKind::sphere, 10, -4, 4, false);
  RbmEsAdaptive es(task.search_space(), {}, 3);
  const double sigma0 = es.sigma() * es.scales().maxCoeff();
  for (int g = 0; g < 400; ++g) {
    const Population pop = es.ask();
    std::vector<double> f;
    for (const Genotype& x : pop) f.push_back(TestFunction::value(TestFunctionKind::sphere, x));
    es.tell(pop, f);
  }
  // Steps follow the distance to the optimum down (a fixed sigma2 cannot), and in frame units the parents
  // keep the hidden units away from saturation (the published settings saturate them within 2000
  // generations on B1).
  EXPECT_LT(es.sigma() * es.scales().maxCoeff(), 1e-3 * sigma0);
  EXPECT_LT(es.mean().norm(), 1e-2);
  EXPECT_GT(es.hidden_activity(), 0.2);
}

TEST(RbmEsAdaptive, PerCoordinateScalesFollowTheConditioning) {
  // On the ellipsoid the scale of the most weighted coordinate ends far below that of the least weighted.
  const TestFunction task = make_function(TestFunctionKind::ellipsoid, 8, -4, 4, false);
  RbmEsAdaptive es(task.search_space(), {}, 5);
  for (int g = 0; g < 600; ++g) {
    const Population pop = es.ask();
    std::vector<double> f;
    for (const Genotype& x : pop) f.push_back(TestFunction::value(TestFunctionKind::ellipsoid, x));
    es.tell(pop, f);
  }
  EXPECT_GT(es.scales()[0] / es.scales()[7], 30.0) << es.scales().transpose();
}

TEST(RbmEsAdaptive, FirstPopulationIsUniformAndDefaultsFollowTheirFormulas) {
  SearchSpace space = SearchSpace::unbounded(3, -2, 5);
  RbmEsAdaptive es(space, {}, 4);
  const Population first = es.ask();
  ASSERT_EQ(first.size(), 7u);  // 4 + floor(3 ln 3)
  for (const Genotype& x : first) EXPECT_TRUE((x.array() >= -2).all() && (x.array() < 5).all());
  EXPECT_EQ(es.parent_count(), 3);
  EXPECT_DOUBLE_EQ(es.scales()[0], 7.0 / std::sqrt(12.0));
  const nlohmann::json p = es.parameters();
  EXPECT_EQ(p["offspring"], 7);
  EXPECT_EQ(p["parents"], 3);
  EXPECT_GT(p["step_path_rate"].get<double>(), 0.0);
  // The resolved parameters make the same optimiser again.
  auto again = make_optimizer("rbm-es-adaptive", space, p, 4);
  EXPECT_EQ(again->ask(), first);
}

TEST(RbmEsAdaptive, OffspringRespectTheHardBounds) {
  const TestFunction task = make_function(TestFunctionKind::sphere, 4, 1.0, 3.0, true);
  auto optimizer = make_optimizer("rbm-es-adaptive", task.search_space(), {}, 3);
  for (int g = 0; g < 200 && optimizer->stop_reason() == StopReason::none; ++g) {
    const Population pop = optimizer->ask();
    std::vector<double> f;
    for (const Genotype& x : pop) {
      ASSERT_TRUE((x.array() >= 1.0).all() && (x.array() <= 3.0).all()) << x.transpose();
      f.push_back(TestFunction::value(TestFunctionKind::sphere, x));
    }
    optimizer->tell(pop, f);
  }
  EXPECT_LT(optimizer->best().fitness, 4.0 + 1e-6);  // the box optimum (1, 1, 1, 1)
}

TEST(RbmEsAdaptive, SameSeedSameRunForSerialAndOpenMp) {
  const TestFunction task = make_function(TestFunctionKind::rosenbrock, 5, -4, 4, false);
  RunOptions options;
  options.budget.max_generations = 100;
  auto a = make_optimizer("rbm-es-adaptive", task.search_space(), {}, 17);
  auto b = make_optimizer("rbm-es-adaptive", task.search_space(), {}, 17);
  SerialEvaluator serial;
  OpenMpEvaluator threads(2);
  const RunResult ra = run(*a, task, serial, options);
  const RunResult rb = run(*b, task, threads, options);
  EXPECT_EQ(ra.to_json(false), rb.to_json(false));
  EXPECT_EQ(a->save_state(), b->save_state());
}

TEST(RbmEsAdaptive, SaveAndLoadMidRunContinuesBitForBit) {
  test::expect_save_and_load_continue_bit_for_bit("rbm-es-adaptive", {{"momentum", 0.9}, {"cd_updates", 2}});
}

TEST(RbmEsAdaptive, CandidatesOfTheCallersOwnAreAccepted) {
  // Told points that were not asked (here: the asked ones shifted) still update the frame without error.
  const TestFunction task = make_function(TestFunctionKind::sphere, 3, -1, 1, false);
  RbmEsAdaptive es(task.search_space(), {}, 2);
  for (int g = 0; g < 20; ++g) {
    Population pop = es.ask();
    for (Genotype& x : pop) x.array() += 0.01;
    std::vector<double> f;
    for (const Genotype& x : pop) f.push_back(TestFunction::value(TestFunctionKind::sphere, x));
    es.tell(pop, f);
  }
  EXPECT_TRUE(std::isfinite(es.sigma()) && es.sigma() > 0.0);
}

TEST(RbmEsAdaptive, LoadRejectsForeignStates) {
  const SearchSpace space = SearchSpace::unbounded(3, -1, 1);
  RbmEsAdaptive es(space, {}, 1);
  RbmEsAdaptive other_hidden(space, {.hidden = 4}, 1);
  EXPECT_THROW(other_hidden.load_state(es.save_state()), StateError);
  auto paper = make_optimizer("rbm-es", space, {}, 1);
  EXPECT_THROW(es.load_state(paper->save_state()), StateError);
  nlohmann::json broken = es.save_state();
  broken["state"]["mean"] = nlohmann::json::array({1.0});
  EXPECT_THROW(es.load_state(broken), StateError);
}

TEST(RbmEsAdaptive, ParametersReadBackAsWritten) {
  RbmEsAdaptiveParameters p;
  p.hidden = 7;
  p.mean_rate = 0.3;
  p.recentre = false;
  p.max_scale = 10.0;
  EXPECT_EQ(RbmEsAdaptiveParameters::from_json("rbm-es-adaptive", p.to_json()).to_json(), p.to_json());
  EXPECT_EQ(RbmEsAdaptiveParameters::from_json("rbm-es-adaptive", nullptr).to_json(),
            RbmEsAdaptiveParameters{}.to_json());
}

TEST(RbmEsAdaptive, InvalidParametersNameTheField) {
  const SearchSpace space = SearchSpace::unbounded(2, -1, 1);
  const std::pair<const char*, nlohmann::json> bad[] = {
      {"offspring", 1},
      {"parents", -1},
      {"hidden", 0},
      {"gibbs_steps", 0},
      {"model_variance", 0.0},
      {"initial_scale", -1.0},
      {"mean_rate", 0.0},
      {"mean_rate", 1.5},
      {"step_path_rate", 2.0},
      {"step_damping", -1.0},
      {"scale_rate", 1.5},
      {"scale_rate", -0.5},
      {"momentum", 1.0},
      {"learning_rate", -1.0},
      {"cd_updates", -1},
      {"weight_decay", -1.0},
      {"max_gradient_norm", -1.0},
      {"weight_init_sd", -0.1},
      {"min_step", 2.0},
      {"max_scale", 0.5},
      {"hidden", "ten"},
      {"hidden", 2.5},
      {"recentre", 1},
      {"model_variance", "inf"},
      {"sigma", 1.0},
  };
  for (const auto& [field, value] : bad) {
    try {
      make_optimizer("rbm-es-adaptive", space, {{field, value}}, 1);
      ADD_FAILURE() << field << " = " << value.dump() << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), std::string("rbm-es-adaptive.") + field) << e.what();
    }
  }
  try {
    make_optimizer("rbm-es-adaptive", space, {{"parents", 5}, {"offspring", 5}}, 1);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "rbm-es-adaptive.parents");
  }
}

TEST(RbmEsAdaptive, ExplodingModelIsAnErrorNamingTheGeneration) {
  const TestFunction task = make_function(TestFunctionKind::sphere, 2, -1, 1, false);
  auto es = make_optimizer("rbm-es-adaptive", task.search_space(), {{"learning_rate", 1e300}}, 1);
  try {
    for (int g = 0; g < 10; ++g) {
      const Population pop = es->ask();
      std::vector<double> f;
      for (const Genotype& x : pop) f.push_back(TestFunction::value(TestFunctionKind::sphere, x));
      es->tell(pop, f);
    }
    FAIL() << "the RBM's weights overflowed silently";
  } catch (const RbmNumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("rbm-es-adaptive generation"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace compctl
