#include <gtest/gtest.h>

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/cmaes.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <functional>
#include <limits>
#include <set>

namespace compctl {
namespace {

// A task from a function and a space, for the shapes the test functions do not offer (constant, noise,
// shifted optimum in a box).
class FunctionTask final : public Task {
 public:
  using Function = std::function<double(const Genotype&, const EvalContext&)>;
  FunctionTask(SearchSpace space, Function f) : space_(std::move(space)), f_(std::move(f)) {}
  std::string name() const override { return "test-function-task"; }
  SearchSpace search_space() const override { return space_; }
  double evaluate(const Genotype& x, const EvalContext& c) const override { return f_(x, c); }
  std::unique_ptr<Task> clone() const override { return std::make_unique<FunctionTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }

 private:
  SearchSpace space_;
  Function f_;
};

TestFunction test_function(TestFunctionKind kind, int n) {
  TestFunctionSettings s;
  s.dimension = n;
  return TestFunction(kind, s);
}

std::unique_ptr<Optimizer> make(const std::string& name, const Task& task, std::uint64_t seed,
                                const nlohmann::json& p = nlohmann::json::object()) {
  return make_optimizer(name, task.search_space(), p, seed);
}

RunResult run_to_target(Optimizer& o, const Task& task, std::uint64_t max_evaluations) {
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = max_evaluations;
  options.budget.target = 1e-8;
  return run(o, task, serial, options);
}

// Evaluations to f < 1e-8, or max_evaluations + 1 when the target was missed.
std::uint64_t evaluations_to_target(const std::string& name, const Task& task, std::uint64_t seed,
                                    std::uint64_t max_evaluations, const nlohmann::json& p = nlohmann::json::object()) {
  auto o = make(name, task, seed, p);
  const RunResult r = run_to_target(*o, task, max_evaluations);
  return r.evaluations_to_target.value_or(max_evaluations + 1);
}

std::uint64_t median(std::vector<std::uint64_t> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// --- strategy parameters ------------------------------------------------------------------------------------

TEST(CmaesStrategy, MatchesPycmaDefaults) {
  // pycma 4.x, n = 10, lambda = 10 (printed from es.sp and es.adapt_sigma): weights 0.4563, 0.2708, 0.1622,
  // 0.0852, 0.0255; mueff 3.167; cs 0.3196; damps 1.3196; cc 0.2950; c1 0.01528; cmu 0.02355.
  const CmaesStrategy s = CmaesStrategy::make(10, 10, 5, true, false);
  EXPECT_NEAR(s.weights[0], 0.4563, 1e-4);
  EXPECT_NEAR(s.weights[4], 0.0255, 1e-4);
  EXPECT_NEAR(s.mueff, 3.167, 1e-3);
  EXPECT_NEAR(s.cs, 0.3196, 1e-4);
  EXPECT_NEAR(s.damps, 1.3196, 1e-4);
  EXPECT_NEAR(s.cc, 0.2950, 1e-4);
  EXPECT_NEAR(s.c1, 0.01528, 1e-5);
  EXPECT_NEAR(s.cmu, 0.02355, 1e-5);
  EXPECT_NEAR(s.weights.head(5).sum(), 1.0, 1e-15);
  // Active: the worst five are negative, increasingly so, and sum to -min(alpha_mu, alpha_mueff, alpha_posdef).
  for (int i = 5; i < 10; ++i) EXPECT_LT(s.weights[i], 0.0);
  for (int i = 5; i < 9; ++i) EXPECT_GT(s.weights[i], s.weights[i + 1]);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 6; i <= 10; ++i) {
    const double raw = std::log(5.5) - std::log(i);
    sum += raw;
    sum2 += raw * raw;
  }
  const double alpha_mu = 1.0 + s.c1 / s.cmu;
  const double alpha_mueff = 1.0 + 2.0 * (sum * sum / sum2) / (s.mueff + 2.0);
  const double alpha_posdef = (1.0 - s.c1 - s.cmu) / (10.0 * s.cmu);
  EXPECT_NEAR(-s.weights.tail(5).sum(), std::min({alpha_mu, alpha_mueff, alpha_posdef}), 1e-12);

  const CmaesStrategy passive = CmaesStrategy::make(10, 10, 5, false, false);
  EXPECT_EQ(passive.weights.tail(5), Eigen::VectorXd::Zero(5));
  const CmaesStrategy sep = CmaesStrategy::make(10, 10, 5, true, true);
  EXPECT_NEAR(sep.c1, s.c1 * 4.0, 1e-15);  // (n + 2) / 3 = 4
  EXPECT_THROW(CmaesStrategy::make(10, 10, 11, true, false), std::invalid_argument);
}

TEST(CmaesParameters, ResolvedDefaultsAndRoundTrip) {
  const TestFunction sphere = test_function(TestFunctionKind::sphere, 10);
  auto o = make("cma-es", sphere, 1);
  const nlohmann::json p = o->parameters();
  EXPECT_EQ(p["popsize"], 10);  // 4 + floor(3 ln 10)
  EXPECT_EQ(p["mu"], 5);
  EXPECT_EQ(p["sigma0"], 2.0);         // 0.25 * width 8 of [-4, 4]
  EXPECT_EQ(p["tolstagnation"], 416);  // int(100 + 100 * 10^1.5 / 10)
  EXPECT_EQ(p["restarts"], "ipop");
  EXPECT_EQ(p["active"], true);
  // The resolved parameters rebuild the same optimiser.
  auto again = make("cma-es", sphere, 1, p);
  EXPECT_EQ(again->parameters(), p);
  EXPECT_EQ(again->ask(), o->ask());

  EXPECT_EQ(make("cma-es-plain", sphere, 1)->parameters()["restarts"], "none");
  EXPECT_EQ(make("bipop-cma-es", sphere, 1)->parameters()["restarts"], "bipop");
  EXPECT_EQ(make("sep-cma-es", sphere, 1)->parameters()["separable"], true);
  EXPECT_EQ(make("sep-cma-es", sphere, 1)->parameters()["restarts"], "ipop");
  EXPECT_EQ(make("sep-cma-es", sphere, 1)->name(), "sep-cma-es");
}

TEST(CmaesParameters, InvalidValuesNameTheField) {
  const SearchSpace space = SearchSpace::unbounded(10, -4, 4);
  const auto field_of = [&](const std::string& name, const nlohmann::json& p) -> std::string {
    try {
      make_optimizer(name, space, p, 1);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "(no error)";
  };
  EXPECT_EQ(field_of("cma-es", {{"popsize", 1}}), "cma-es.popsize");
  EXPECT_EQ(field_of("cma-es", {{"popsize", 2.5}}), "cma-es.popsize");
  EXPECT_EQ(field_of("cma-es", {{"popsize", "ten"}}), "cma-es.popsize");
  EXPECT_EQ(field_of("bipop-cma-es", {{"popsize", 0}}), "bipop-cma-es.popsize");
  EXPECT_EQ(field_of("cma-es", {{"sigma0", 0.0}}), "cma-es.sigma0");
  EXPECT_EQ(field_of("cma-es", {{"sigma0", -1.0}}), "cma-es.sigma0");
  EXPECT_EQ(field_of("cma-es", {{"popsize", 6}, {"mu", 7}}), "cma-es.mu");
  EXPECT_EQ(field_of("cma-es", {{"mu", 11}}), "cma-es.mu");  // the default lambda is 10 at n = 10
  EXPECT_EQ(field_of("cma-es", {{"mu", 0}}), "cma-es.mu");
  EXPECT_EQ(field_of("sep-cma-es", {{"sigma", 1.0}}), "sep-cma-es.sigma");
  EXPECT_EQ(field_of("cma-es", {{"restarts", "sometimes"}}), "cma-es.restarts");
  EXPECT_EQ(field_of("cma-es", {{"incpopsize", 0.5}}), "cma-es.incpopsize");
  EXPECT_EQ(field_of("cma-es", {{"max_restarts", -1}}), "cma-es.max_restarts");
  EXPECT_EQ(field_of("cma-es", {{"tolx", -1e-3}}), "cma-es.tolx");
  EXPECT_EQ(field_of("cma-es", {{"active", 1}}), "cma-es.active");
  EXPECT_EQ(field_of("cma-es", {{"popsize", 12}, {"mu", 12}}), "(no error)");
  try {
    make_optimizer("cma-es", space, {{"sigma0", -1.0}}, 1);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.value(), "-1");  // value_text(), the one number formatter of error messages
  }
}

// --- convergence ------------------------------------------------------------------------------------------
// Bounds are 1.5x pycma's medians (11 seeds, sigma0 = 2, start uniform in [-4, 4]) where those are known
// (n = 10: sphere 1480, ellipsoid 4110, Rosenbrock 5550); n = 5 bounds scale them by the evaluations' rough
// proportionality to n.

TEST(CmaesConvergence, Sphere) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    EXPECT_LT(evaluations_to_target("cma-es", test_function(TestFunctionKind::sphere, 5), seed, 20000), 1200u);
    EXPECT_LT(evaluations_to_target("cma-es", test_function(TestFunctionKind::sphere, 10), seed, 20000), 2220u);
  }
}

TEST(CmaesConvergence, Ellipsoid) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    EXPECT_LT(evaluations_to_target("cma-es", test_function(TestFunctionKind::ellipsoid, 5), seed, 50000), 3100u);
    EXPECT_LT(evaluations_to_target("cma-es", test_function(TestFunctionKind::ellipsoid, 10), seed, 50000), 6170u);
  }
}

TEST(CmaesConvergence, RosenbrockWithRestartsNeverFails) {
  for (int n : {5, 10}) {
    std::vector<std::uint64_t> evals;
    for (std::uint64_t seed = 1; seed <= 7; ++seed) {
      evals.push_back(evaluations_to_target("cma-es", test_function(TestFunctionKind::rosenbrock, n), seed, 200000));
      EXPECT_LE(evals.back(), 200000u) << "n = " << n << ", seed " << seed << " missed the target";
    }
    EXPECT_LT(median(evals), n == 5 ? 4200u : 8330u) << "n = " << n;
  }
}

TEST(CmaesConvergence, ActiveUpdateHelpsOnTheEllipsoid) {
  // The active update's raison d'etre (Jastrebski & Arnold 2006): faster adaptation to ill-conditioning.
  std::vector<std::uint64_t> active, passive;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const TestFunction f = test_function(TestFunctionKind::ellipsoid, 10);
    active.push_back(evaluations_to_target("cma-es-plain", f, seed, 50000));
    passive.push_back(evaluations_to_target("cma-es-plain", f, seed, 50000, {{"active", false}}));
  }
  EXPECT_LT(median(active), median(passive));
}

TEST(CmaesConvergence, SeparableLearnsTheEllipsoidFasterThanTheFullModel) {
  std::vector<std::uint64_t> sep, full;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const TestFunction f = test_function(TestFunctionKind::ellipsoid, 10);
    sep.push_back(evaluations_to_target("sep-cma-es", f, seed, 50000));
    full.push_back(evaluations_to_target("cma-es", f, seed, 50000));
    EXPECT_LE(sep.back(), 50000u);
  }
  // Its learning rates are (n + 2) / 3 = 4 times the full model's on a problem without correlations.
  EXPECT_LT(median(sep), median(full));
  EXPECT_LT(median(sep), 4110u);
}

// --- bounds -----------------------------------------------------------------------------------------------

TEST(CmaesBounds, CandidatesStayInTheBoxAndFindTheOptimumOnItsBoundary) {
  // Sphere around c; the box [-1, 1]^5 cuts c's first and third coordinates, so the optimum is (1, 0.5,
  // -1, 0.25, 0) with value 1 + 4 = 5.
  const Eigen::VectorXd c = (Eigen::VectorXd(5) << 2.0, 0.5, -3.0, 0.25, 0.0).finished();
  const SearchSpace space = SearchSpace::box(5, -1.0, 1.0);
  for (const bool separable : {false, true}) {
    const std::string name = separable ? "separable" : "full";
    auto o = make_optimizer("cma-es-plain", space, {{"separable", separable}}, 7);
    for (int g = 0; g < 2000 && o->stop_reason() == StopReason::none; ++g) {
      const Population pop = o->ask();
      std::vector<double> f;
      for (const Genotype& x : pop) {
        ASSERT_TRUE((x.array() >= -1.0).all() && (x.array() <= 1.0).all()) << name << ": " << x.transpose();
        f.push_back((x - c).squaredNorm());
      }
      o->tell(pop, f);
    }
    EXPECT_NE(o->stop_reason(), StopReason::none) << name << " did not converge in 2000 generations";
    EXPECT_NEAR(o->best().fitness, 5.0, 1e-9) << name;
    EXPECT_NEAR(o->best().x[0], 1.0, 1e-9) << name;
    EXPECT_NEAR(o->best().x[2], -1.0, 1e-9) << name;
    EXPECT_NEAR(o->best().x[1], 0.5, 1e-4) << name;
    EXPECT_NEAR(o->best().x[3], 0.25, 1e-4) << name;
  }
}

TEST(CmaesBounds, OneSidedBound) {
  // x >= 0 only, sphere around -1: optimum at 0 with value n.
  const double inf = std::numeric_limits<double>::infinity();
  SearchSpace space{Eigen::VectorXd::Zero(4), Eigen::VectorXd::Constant(4, inf), Eigen::VectorXd::Zero(4),
                    Eigen::VectorXd::Constant(4, 3.0)};
  FunctionTask task(space, [](const Genotype& x, const EvalContext&) {
    if ((x.array() < 0.0).any()) return std::numeric_limits<double>::quiet_NaN();  // must never be asked
    return (x.array() + 1.0).square().sum() - 4.0;
  });
  auto o = make("cma-es-plain", task, 3);
  const RunResult r = run_to_target(*o, task, 20000);
  EXPECT_EQ(r.non_finite, 0u);
  EXPECT_TRUE(r.evaluations_to_target.has_value()) << "best " << r.best.fitness;
}

// --- stop criteria ----------------------------------------------------------------------------------------

TEST(CmaesStop, FlatFunctionStopsWithTolfun) {
  FunctionTask flat(SearchSpace::unbounded(6, -4, 4), [](const Genotype&, const EvalContext&) { return 3.0; });
  auto o = make("cma-es-plain", flat, 1);
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = 100000;
  const RunResult r = run(*o, flat, serial, options);
  EXPECT_EQ(r.stop_reason, StopReason::tolfun);
  EXPECT_EQ(r.generations, 1u);  // the range of one generation and of the history are both zero

  // With tolfun off, the flat-fitness rule (tolflatfitness = 1 tolerated generation) stops it one later.
  auto flat_rule = make("cma-es-plain", flat, 1, {{"tolfun", 0.0}});
  const RunResult r2 = run(*flat_rule, flat, serial, options);
  EXPECT_EQ(r2.stop_reason, StopReason::tolfun);
  EXPECT_EQ(r2.generations, 2u);
}

TEST(CmaesStop, TinyDistributionStopsWithTolx) {
  const TestFunction sphere = test_function(TestFunctionKind::sphere, 5);
  auto o = make("cma-es-plain", sphere, 2, {{"tolx", 1e-3}});
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = 100000;
  const RunResult r = run(*o, sphere, serial, options);
  EXPECT_EQ(r.stop_reason, StopReason::tolx);
  const auto& cmaes = dynamic_cast<const Cmaes&>(*o);
  EXPECT_LT(cmaes.sigma(), 1e-2);
  EXPECT_GT(r.best.fitness, 1e-12);  // stopped long before tolfun could fire
}

TEST(CmaesStop, IllConditioningStopsWithCondition) {
  const TestFunction ellipsoid = test_function(TestFunctionKind::ellipsoid, 8);
  auto o = make("cma-es-plain", ellipsoid, 1, {{"tolconditioncov", 1e3}});
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = 100000;
  EXPECT_EQ(run(*o, ellipsoid, serial, options).stop_reason, StopReason::condition);
  EXPECT_GT(dynamic_cast<const Cmaes&>(*o).condition(), 1e3);
}

TEST(CmaesStop, PureNoiseStopsWithStagnation) {
  FunctionTask noise(SearchSpace::unbounded(4, -4, 4),
                     [](const Genotype&, const EvalContext& c) { return c.rng().uniform(); });
  auto o = make("cma-es-plain", noise, 1, {{"tolstagnation", 40}});
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_generations = 5000;
  const RunResult r = run(*o, noise, serial, options);
  EXPECT_EQ(r.stop_reason, StopReason::stagnation);
  EXPECT_GE(r.generations, 40u);
}

TEST(CmaesStop, ConvergedFarFromTheOriginStopsWithNoEffect) {
  // Only the no-effect criteria can fire: tolfun, tolx and flat fitness are off, and the mean's magnitude
  // (1000) makes steps vanish in its last bits long before C degenerates.
  const Eigen::VectorXd c = Eigen::VectorXd::Constant(4, 1000.0);
  FunctionTask far(SearchSpace::unbounded(4, 996, 1004),
                   [c](const Genotype& x, const EvalContext&) { return (x - c).squaredNorm(); });
  auto o = make("cma-es-plain", far, 1, {{"tolfun", 0.0}, {"tolx", 0.0}, {"tolflatfitness", 1000000}});
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_generations = 20000;
  EXPECT_EQ(run(*o, far, serial, options).stop_reason, StopReason::no_effect);
}

// --- restarts ---------------------------------------------------------------------------------------------

std::vector<int> popsizes_until_stop(Optimizer& o, const Task& task) {
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = 1000000;
  std::vector<int> sizes;
  options.callbacks.push_back([&](const GenerationRecord&, const Optimizer& opt) {
    sizes.push_back(static_cast<int>(opt.evaluations()));
    return true;
  });
  run(o, task, serial, options);
  // Evaluations after each generation, differenced: the size of each generation.
  std::vector<int> per_generation;
  int previous = 0;
  for (int e : sizes) {
    per_generation.push_back(e - previous);
    previous = e;
  }
  return per_generation;
}

TEST(CmaesRestarts, IpopDoublesThePopulation) {
  // A flat function ends every run after one generation (tolfun), so each generation is a new run.
  FunctionTask flat(SearchSpace::unbounded(10, -4, 4), [](const Genotype&, const EvalContext&) { return 0.0; });
  auto o = make("cma-es", flat, 1, {{"max_restarts", 4}});
  EXPECT_EQ(popsizes_until_stop(*o, flat), (std::vector<int>{10, 20, 40, 80, 160}));
  EXPECT_EQ(o->stop_reason(), StopReason::tolfun);
  EXPECT_EQ(dynamic_cast<const Cmaes&>(*o).restarts(), 4);

  auto tripled = make("cma-es", flat, 1, {{"max_restarts", 2}, {"incpopsize", 3.0}, {"popsize", 7}});
  EXPECT_EQ(popsizes_until_stop(*tripled, flat), (std::vector<int>{7, 21, 63}));
}

TEST(CmaesRestarts, BipopInterleavesSmallAndLargeRuns) {
  FunctionTask flat(SearchSpace::unbounded(10, -4, 4), [](const Genotype&, const EvalContext&) { return 0.0; });
  auto o = make("bipop-cma-es", flat, 5, {{"max_restarts", 4}});
  const std::vector<int> sizes = popsizes_until_stop(*o, flat);
  // The large regime doubles as IPOP does; small runs come in between with lambda0 <= lambda < the
  // current large lambda, while their budget is below the large regime's.
  std::vector<int> large;
  int current_large = 10, small = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    if (i == 0 || sizes[i] == 2 * current_large) {
      if (i > 0) current_large = sizes[i];
      large.push_back(sizes[i]);
    } else {
      ++small;
      EXPECT_GE(sizes[i], 10);
      EXPECT_LT(sizes[i], current_large);
    }
  }
  EXPECT_EQ(large, (std::vector<int>{10, 20, 40, 80, 160}));
  EXPECT_GT(small, 0);
  EXPECT_EQ(dynamic_cast<const Cmaes&>(*o).small_runs(), small);
  EXPECT_EQ(o->stop_reason(), StopReason::tolfun);
}

// --- state ------------------------------------------------------------------------------------------------

// Runs `generations` ask/tell steps of o on task, appending every candidate to log.
void step(Optimizer& o, const Task& task, int generations, std::vector<Genotype>& log) {
  for (int g = 0; g < generations && o.stop_reason() == StopReason::none; ++g) {
    const Population pop = o.ask();
    std::vector<double> f;
    for (const Genotype& x : pop) f.push_back(task.evaluate(x, {}));
    log.insert(log.end(), pop.begin(), pop.end());
    o.tell(pop, f);
  }
}

void expect_save_load_continues_exactly(const std::string& name, const Task& task, const nlohmann::json& p, int before,
                                        int after, int min_restarts = 0) {
  SCOPED_TRACE(name);
  std::vector<Genotype> whole, first, second;
  auto uninterrupted = make(name, task, 42, p);
  step(*uninterrupted, task, before + after, whole);

  auto a = make(name, task, 42, p);
  step(*a, task, before, first);
  const std::string text = a->save_state().dump();
  auto b = make(name, task, 999, p);  // another seed: everything must come from the state
  b->load_state(nlohmann::json::parse(text));
  step(*b, task, after, second);

  first.insert(first.end(), second.begin(), second.end());
  ASSERT_EQ(first.size(), whole.size());
  for (std::size_t i = 0; i < whole.size(); ++i) ASSERT_EQ(first[i], whole[i]) << "candidate " << i;
  EXPECT_EQ(b->best().fitness, uninterrupted->best().fitness);
  EXPECT_EQ(b->stop_reason(), uninterrupted->stop_reason());
  nlohmann::json state_b = b->save_state(), state_whole = uninterrupted->save_state();
  state_b.erase("seed");  // the construction seed, which the state does not replace
  state_whole.erase("seed");
  EXPECT_EQ(state_b, state_whole);
  if (min_restarts > 0) {
    EXPECT_GE(dynamic_cast<const Cmaes&>(*a).restarts(), min_restarts) << "too few restarts before the save";
    EXPECT_GT(dynamic_cast<const Cmaes&>(*b).restarts(), dynamic_cast<const Cmaes&>(*a).restarts())
        << "no restart after the load";
  }
}

TEST(CmaesState, SaveLoadContinuesBitForBit) {
  const TestFunction rosenbrock = test_function(TestFunctionKind::rosenbrock, 8);
  expect_save_load_continues_exactly("cma-es", rosenbrock, nlohmann::json::object(), 30, 30);
  expect_save_load_continues_exactly("sep-cma-es", rosenbrock, nlohmann::json::object(), 30, 30);
  // Bounds (the genotype / phenotype transform) and restarts with their counters and BIPOP draws.
  const TestFunction boxed(TestFunctionKind::sphere, {.dimension = 6, .lower = -4.0, .upper = 4.0});
  expect_save_load_continues_exactly("bipop-cma-es", boxed, {{"tolx", 1e-2}}, 90, 120, 1);
}

TEST(CmaesState, SaveBetweenAskAndTell) {
  const TestFunction sphere = test_function(TestFunctionKind::sphere, 5);
  auto a = make("cma-es", sphere, 3);
  std::vector<Genotype> log;
  step(*a, sphere, 10, log);
  const Population asked = a->ask();
  auto b = make("cma-es", sphere, 4);
  b->load_state(nlohmann::json::parse(a->save_state().dump()));
  std::vector<double> f;
  for (const Genotype& x : asked) f.push_back(sphere.evaluate(x, {}));
  a->tell(asked, f);
  b->tell(asked, f);  // b accepts a's pending candidates
  EXPECT_EQ(a->ask(), b->ask());
}

TEST(CmaesState, RejectsForeignStatesAndCandidates) {
  const TestFunction sphere = test_function(TestFunctionKind::sphere, 5);
  auto full = make("cma-es", sphere, 1);
  auto sep = make("cma-es", sphere, 1, {{"separable", true}});
  EXPECT_THROW(sep->load_state(full->save_state()), StateError);  // C is n x n, not a diagonal
  auto other = make("sep-cma-es", sphere, 1);
  EXPECT_THROW(other->load_state(full->save_state()), StateError);  // another optimiser
  nlohmann::json broken = full->save_state();
  broken["state"]["run"]["mu"] = 99;
  EXPECT_THROW(full->load_state(broken), StateError);

  Population pop = full->ask();
  pop[0][0] += 1.0;
  EXPECT_THROW(full->tell(pop, std::vector<double>(pop.size(), 1.0)), std::invalid_argument);
}

// --- determinism ------------------------------------------------------------------------------------------

TEST(CmaesDeterminism, SerialAndOpenMpGiveTheSameRun) {
  const TestFunction rosenbrock = test_function(TestFunctionKind::rosenbrock, 10);
  RunOptions options;
  options.budget.max_evaluations = 3000;
  for (const std::string name : {"cma-es", "bipop-cma-es", "sep-cma-es"}) {
    auto a = make(name, rosenbrock, 17);
    auto b = make(name, rosenbrock, 17);
    SerialEvaluator serial;
    OpenMpEvaluator threads(2);
    const RunResult ra = run(*a, rosenbrock, serial, options);
    const RunResult rb = run(*b, rosenbrock, threads, options);
    EXPECT_EQ(ra.to_json(false), rb.to_json(false)) << name;
    EXPECT_EQ(ra.best.x, rb.best.x) << name;
    auto c = make(name, rosenbrock, 18);
    EXPECT_NE(run(*c, rosenbrock, serial, options).best.x, ra.best.x) << name << ": the seed must matter";
  }
}

}  // namespace
}  // namespace compctl
