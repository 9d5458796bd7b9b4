#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/state_log.hpp>
#include <compctl/optimizers/nlopt_optimizer.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace compctl {
namespace {

TestFunction function(TestFunctionKind kind, int n) { return TestFunction(kind, {.dimension = n}); }

std::vector<std::string> registered_nlopt_names() {
  std::vector<std::string> names;
  for (const auto& info : registered_optimizers())
    if (info.name.rfind("nlopt:", 0) == 0) names.push_back(info.name);
  return names;
}

// Memory mappings of this process: a run's stack (and its guard page) left behind by a destroyed optimiser
// would add at least one each. glibc's malloc maps and unmaps a few regions of its own, hence the slack.
std::size_t memory_mappings() {
  std::ifstream maps("/proc/self/maps");
  std::size_t n = 0;
  for (std::string line; std::getline(maps, line);) ++n;
  return n;
}
constexpr std::size_t kMappingSlack = 16;

RunResult run_evaluations(Optimizer& optimizer, const Task& task, std::uint64_t evaluations,
                          Evaluator* evaluator = nullptr, std::optional<double> target = std::nullopt) {
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = evaluations;
  options.budget.target = target;
  return run(optimizer, task, evaluator ? *evaluator : serial, options);
}

std::unique_ptr<Optimizer> make(const std::string& algorithm, const SearchSpace& space, std::uint64_t seed,
                                const nlohmann::json& parameters = nlohmann::json::object()) {
  return make_optimizer("nlopt:" + algorithm, space, parameters, seed);
}

// One run of each algorithm, started, before a test counts mappings: what the runtime maps once, at the first
// fibers' stacks (ThreadSanitizer: about 21 mappings, none for later stacks), is then not taken for a leak.
void map_first_stacks(const std::vector<std::string>& algorithms, const SearchSpace& space) {
  for (const std::string& algorithm : algorithms) make(algorithm, space, 1)->ask();
}

TEST(NloptOptimizer, RegistersTheDerivativeFreeAlgorithmsAndNoGradientOnes) {
  const std::vector<std::string> names = registered_nlopt_names();
  std::vector<std::string> expected;
  for (const auto& a : NloptOptimizer::algorithms()) expected.push_back("nlopt:" + a);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names, expected);
  for (const char* required : {"LN_BOBYQA", "LN_NEWUOA", "LN_NEWUOA_BOUND", "LN_SBPLX", "LN_COBYLA", "LN_NELDERMEAD",
                               "LN_PRAXIS", "GN_CRS2_LM", "GN_ISRES", "GN_ESCH", "GN_DIRECT", "GN_DIRECT_L",
                               "GN_DIRECT_L_RAND", "GN_ORIG_DIRECT", "GN_ORIG_DIRECT_L", "GN_MLSL", "GN_MLSL_LDS"})
    EXPECT_NE(std::find(names.begin(), names.end(), std::string("nlopt:") + required), names.end()) << required;
  for (const auto& name : names) {
    EXPECT_TRUE(name.rfind("nlopt:LN_", 0) == 0 || name.rfind("nlopt:GN_", 0) == 0) << name;
    EXPECT_EQ(name.find("AUGLAG"), std::string::npos) << name;
  }
  const SearchSpace space = SearchSpace::unbounded(2, -1, 1);
  for (const char* gradient : {"LD_LBFGS", "LD_MMA", "LD_SLSQP", "GD_STOGO", "GD_MLSL", "LN_AUGLAG", "AUGLAG"})
    EXPECT_THROW(make(gradient, space, 1), ConfigError) << gradient;
}

TEST(NloptOptimizer, UnknownAlgorithmIsAConfigErrorNamingIt) {
  const SearchSpace space = SearchSpace::unbounded(2, -1, 1);
  try {
    make("LN_FOO", space, 1);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.value().find("nlopt:LN_FOO"), std::string::npos) << e.what();
  }
  try {
    NloptOptimizer("LD_LBFGS", space, {}, 1);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "nlopt.algorithm");
    EXPECT_NE(e.value().find("LD_LBFGS"), std::string::npos);
  }
}

TEST(NloptOptimizer, ParametersValidateNameTheFieldAndRoundTrip) {
  const std::string owner = "nlopt:LN_SBPLX";
  const NloptParameters defaults = NloptParameters::from_json(owner, nlohmann::json::object());
  EXPECT_EQ(defaults.to_json(), NloptParameters{}.to_json());
  const nlohmann::json custom = {
      {"xtol_rel", 1e-6},  {"xtol_abs", 1e-9},    {"ftol_rel", 1e-12}, {"ftol_abs", 1e-14},
      {"maxeval", 77},     {"initial_step", 0.1}, {"population", 30},  {"local_algorithm", "LN_SBPLX"},
      {"start", "center"}, {"global_box", 2.5}};
  EXPECT_EQ(NloptParameters::from_json(owner, custom).to_json(), custom);

  const std::vector<std::pair<nlohmann::json, std::string>> bad = {
      {{{"xtol", 1e-3}}, "xtol"},
      {{{"xtol_rel", -1.0}}, "xtol_rel"},
      {{{"xtol_rel", "tight"}}, "xtol_rel"},
      {{{"ftol_abs", -1e-3}}, "ftol_abs"},
      {{{"maxeval", -5}}, "maxeval"},
      {{{"initial_step", 0.0}}, "initial_step"},
      {{{"population", -1}}, "population"},
      {{{"local_algorithm", "LD_MMA"}}, "local_algorithm"},
      {{{"local_algorithm", "GN_CRS2_LM"}}, "local_algorithm"},
      {{{"start", "random"}}, "start"},
      {{{"global_box", 0.5}}, "global_box"},
  };
  for (const auto& [overrides, field] : bad) {
    try {
      NloptParameters::from_json(owner, overrides);
      ADD_FAILURE() << overrides.dump();
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), owner + "." + field) << overrides.dump();
    }
  }
  // Through the registry, too.
  EXPECT_THROW(make("LN_SBPLX", SearchSpace::unbounded(2, -1, 1), 1, {{"xtol_rel", -1.0}}), ConfigError);
}

// The start is a uniform sample of [-4, 4]^5 (the default), never the optimum itself.
TEST(NloptOptimizer, LocalAlgorithmsReachOneEMinus8OnSphere5D) {
  const TestFunction task = function(TestFunctionKind::sphere, 5);
  const std::vector<std::pair<std::string, std::uint64_t>> budgets = {
      {"LN_BOBYQA", 300}, {"LN_SBPLX", 3000}, {"LN_NELDERMEAD", 3000}};
  for (const auto& [algorithm, budget] : budgets) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      auto optimizer = make(algorithm, task.search_space(), seed);
      const RunResult r = run_evaluations(*optimizer, task, budget, nullptr, 1e-8);
      EXPECT_EQ(r.stop_reason, StopReason::target_reached)
          << algorithm << " seed " << seed << ": best " << r.best.fitness << " after " << r.evaluations;
      EXPECT_LE(r.best.fitness, 1e-8);
      EXPECT_GT(r.history.front().best_fitness, 1e-2) << "started at the optimum";
      std::printf("[measured] %s seed %llu: %llu evaluations to 1e-8\n", algorithm.c_str(),
                  static_cast<unsigned long long>(seed), static_cast<unsigned long long>(r.evaluations));
    }
  }
}

// Rastrigin's initial region [-4, 4]^2 holds 81 local minima; the global one's basin is |x_i| < 0.5.
TEST(NloptOptimizer, Crs2FindsTheGlobalMinimumOfRastrigin2D) {
  const TestFunction task = function(TestFunctionKind::rastrigin, 2);
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    auto optimizer = make("GN_CRS2_LM", task.search_space(), seed);
    const RunResult r = run_evaluations(*optimizer, task, 2000, nullptr, 1e-3);
    EXPECT_LT(r.best.fitness, 1e-3) << "seed " << seed;
    EXPECT_LT(r.best.x.cwiseAbs().maxCoeff(), 0.5) << "seed " << seed;
    std::printf("[measured] GN_CRS2_LM Rastrigin-2D seed %llu: best %.3g after %llu evaluations\n",
                static_cast<unsigned long long>(seed), r.best.fitness, static_cast<unsigned long long>(r.evaluations));
  }
}

class ThrowingTask final : public Task {
 public:
  explicit ThrowingTask(int fail_at) : fail_at_(fail_at) {}
  std::string name() const override { return "throwing"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(3, -2, 2); }
  double evaluate(const Genotype& x, const EvalContext&) const override {
    if (++calls_ == fail_at_) throw std::runtime_error("simulated crash");
    return x.squaredNorm();
  }
  ThreadSafety thread_safety() const override { return ThreadSafety::none; }
  std::unique_ptr<Task> clone() const override { return std::make_unique<ThrowingTask>(fail_at_); }
  nlohmann::json describe() const override { return {{"name", name()}}; }

 private:
  int fail_at_;
  mutable std::atomic<int> calls_{0};
};

TEST(NloptOptimizer, ThrowingTaskGivesEvaluationErrorAndTheOptimiserIsDestroyedCleanly) {
  const std::vector<std::string> algorithms = {"LN_BOBYQA", "GN_CRS2_LM", "GN_MLSL_LDS", "GN_ORIG_DIRECT"};
  map_first_stacks(algorithms, ThrowingTask(7).search_space());
  const std::size_t mappings_before = memory_mappings();
  for (const std::string& algorithm : algorithms) {
    const ThrowingTask task(7);
    {
      auto optimizer = make(algorithm, task.search_space(), 3);
      try {
        run_evaluations(*optimizer, task, 100);
        ADD_FAILURE() << algorithm << ": no EvaluationError";
      } catch (const EvaluationError& e) {
        EXPECT_EQ(e.original_message(), "simulated crash");
      }
      EXPECT_EQ(optimizer->evaluations(), 6u) << algorithm;
    }  // destroyed while NLopt waits inside its callback for the 7th fitness
    EXPECT_LT(memory_mappings(), mappings_before + kMappingSlack) << algorithm << ": a stack outlived its optimiser";
  }
}

// Optimum at (0.5, 0.5, 0.5), next to a region (x[0] > 1) where the task gives NaN. The base class turns NaN
// into kWorstFitness; NLopt is given "worse than the worst so far" instead.
class NanNextToOptimum final : public Task {
 public:
  std::string name() const override { return "nan-next-to-optimum"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(3, -4, 4); }
  double evaluate(const Genotype& x, const EvalContext&) const override {
    return x[0] > 1.0 ? std::nan("") : (x.array() - 0.5).square().sum();
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<NanNextToOptimum>(); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

TEST(NloptOptimizer, NanFitnessIsHandled) {
  const NanNextToOptimum task;
  std::uint64_t nan_seen = 0;
  for (const auto& name : registered_nlopt_names()) {
    const std::string algorithm = name.substr(6);
    // From the centre, 0: local searches step (2 = a quarter of the region) into the NaN region at once.
    auto optimizer = make(algorithm, task.search_space(), 2, {{"start", "center"}});
    const bool local = !NloptOptimizer::is_global(algorithm);
    const RunResult r = run_evaluations(*optimizer, task, local ? 1000 : 300, nullptr, 1e-8);
    EXPECT_TRUE(std::isfinite(r.best.fitness)) << name;
    EXPECT_LE(r.best.x[0], 1.0) << name;
    EXPECT_EQ(r.non_finite, optimizer->non_finite_count()) << name;
    if (local) {
      EXPECT_LE(r.best.fitness, 1e-8) << name;
    }
    nan_seen += r.non_finite;
    std::printf("[measured] %s: %llu NaN of %llu evaluations, best %.3g, stop %s\n", name.c_str(),
                static_cast<unsigned long long>(r.non_finite), static_cast<unsigned long long>(r.evaluations),
                r.best.fitness, std::string(stop_name(r.stop_reason)).c_str());
  }
  EXPECT_GT(nan_seen, 100u) << "the test no longer reaches the NaN region";
}

// Worst case for NLopt's quadratic models: a start right at the edge of a NaN region and a region of huge
// finite values. Given DBL_MAX or HUGE_VAL there, LN_NEWUOA_BOUND loops forever inside NLopt, LN_NEWUOA
// proposes NaN points and LN_BOBYQA and LN_COBYLA stall (measured with NLopt 2.7.1 directly).
class NanAndHugeNextToOptimum final : public Task {
 public:
  std::string name() const override { return "nan-and-huge"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(3, 0.85, 0.95); }
  double evaluate(const Genotype& x, const EvalContext&) const override {
    if (x[0] > 1.0) return std::nan("");
    if (x[1] > 1.0) return 1e300;
    return (x.array() - 0.5).square().sum();
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<NanAndHugeNextToOptimum>(); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

TEST(NloptOptimizer, HugeAndNonFiniteFitnessDoNotStallQuadraticModelMethods) {
  const NanAndHugeNextToOptimum task;
  for (const char* algorithm : {"LN_NEWUOA_BOUND", "LN_NEWUOA", "LN_BOBYQA", "LN_COBYLA"}) {
    // A step of 20 x the region's width 0.1 = 2, as in the direct measurement.
    auto optimizer = make(algorithm, task.search_space(), 3, {{"initial_step", 20.0}});
    const RunResult r = run_evaluations(*optimizer, task, 3000, nullptr, 1e-8);
    EXPECT_GT(r.non_finite, 0u) << algorithm;
    EXPECT_LE(r.best.fitness, 1e-8) << algorithm << " stopped: " << stop_name(r.stop_reason) << " "
                                    << dynamic_cast<NloptOptimizer&>(*optimizer).outcome();
  }
}

TEST(NloptOptimizer, EveryRegisteredAlgorithmRunsAFewEvaluations) {
  // Unbounded (global algorithms get the initial region) and bounded (everyone gets the hard box).
  const std::vector<SearchSpace> spaces = {SearchSpace::unbounded(3, -4, 4), SearchSpace::box(3, -1, 2),
                                           SearchSpace::unbounded(1, -4, 4)};
  for (const auto& space : spaces) {
    for (const auto& name : registered_nlopt_names()) {
      const std::string algorithm = name.substr(6);
      std::unique_ptr<NloptOptimizer> made;
      try {
        made = std::make_unique<NloptOptimizer>(algorithm, space, NloptParameters{}, 5);
      } catch (const ConfigError& e) {
        // NLopt's own limits (NEWUOA needs 2 dimensions) must come as a ConfigError naming the dimension.
        EXPECT_EQ(space.dimension(), 1) << name << ": " << e.what();
        EXPECT_EQ(e.field(), name);
        EXPECT_EQ(e.value(), "dimension 1");
        std::printf("[measured] %s refuses 1 dimension: %s\n", name.c_str(), e.what());
        continue;
      }
      NloptOptimizer& optimizer = *made;
      const Eigen::VectorXd lower = optimizer.nlopt_lower(), upper = optimizer.nlopt_upper();
      if (NloptOptimizer::is_global(algorithm)) {
        EXPECT_TRUE(lower.allFinite() && upper.allFinite()) << name;
      } else {
        EXPECT_EQ(lower, space.lower) << name;
        EXPECT_EQ(upper, space.upper) << name;
      }
      int told = 0;
      for (; told < 40 && optimizer.stop_reason() == StopReason::none; ++told) {
        const Population candidates = optimizer.ask();
        ASSERT_EQ(candidates.size(), 1u) << name;
        const Genotype& x = candidates[0];
        ASSERT_EQ(x.size(), space.dimension()) << name;
        EXPECT_TRUE((x.array() >= space.lower.array()).all() && (x.array() <= space.upper.array()).all()) << name;
        if (NloptOptimizer::is_global(algorithm)) {
          EXPECT_TRUE((x.array() >= lower.array()).all() && (x.array() <= upper.array()).all()) << name;
        }
        optimizer.tell(candidates, {x.squaredNorm()});
      }
      EXPECT_EQ(optimizer.evaluations(), static_cast<std::uint64_t>(told)) << name;
      if (told < 40) {
        EXPECT_NE(optimizer.outcome(), "") << name;
        EXPECT_TRUE(optimizer.stop_reason() == StopReason::converged) << name << ": " << optimizer.outcome();
      }
    }
  }
}

TEST(NloptOptimizer, GlobalAlgorithmsSearchTheWidenedInitialRegionWhereUnbounded) {
  SearchSpace space = SearchSpace::unbounded(2, -1, 3);
  space.lower[1] = 0.0;  // half-bounded coordinate: [0, inf)
  space.init_lower[1] = 0.5;
  space.init_upper[1] = 1.5;
  NloptOptimizer direct("GN_DIRECT_L", space, {}, 1);
  EXPECT_EQ(direct.nlopt_lower(), Eigen::Vector2d(-1, 0.5));
  EXPECT_EQ(direct.nlopt_upper(), Eigen::Vector2d(3, 1.5));
  NloptParameters wide;
  wide.global_box = 3.0;
  NloptOptimizer crs("GN_CRS2_LM", space, wide, 1);
  EXPECT_EQ(crs.nlopt_lower(), Eigen::Vector2d(-5, 0.0));  // 1 - 1.5 cut at the hard bound 0
  EXPECT_EQ(crs.nlopt_upper(), Eigen::Vector2d(7, 2.5));
  NloptOptimizer bobyqa("LN_BOBYQA", space, wide, 1);
  EXPECT_EQ(bobyqa.nlopt_lower(), space.lower);
  EXPECT_EQ(bobyqa.nlopt_upper(), space.upper);
}

TEST(NloptOptimizer, AskAgainGivesTheSamePointAndTellChecksIt) {
  NloptOptimizer optimizer("LN_SBPLX", SearchSpace::unbounded(2, -1, 1), {}, 4);
  const Population first = optimizer.ask();
  EXPECT_EQ(optimizer.ask()[0], first[0]);
  EXPECT_THROW(optimizer.tell({first[0], first[0]}, {1.0, 1.0}), std::invalid_argument);
  Genotype other = first[0];
  other[0] += 0.5;
  EXPECT_THROW(optimizer.tell({other}, {1.0}), std::invalid_argument);
  EXPECT_EQ(optimizer.ask()[0], first[0]) << "a rejected tell() must not reach NLopt";
  optimizer.tell(first, {first[0].squaredNorm()});
  EXPECT_NE(optimizer.ask()[0], first[0]);
}

TEST(NloptOptimizer, StopsWithCodedReasons) {
  const TestFunction task = function(TestFunctionKind::sphere, 2);
  {
    NloptParameters loose;
    loose.xtol_rel = 1e-4;
    NloptOptimizer optimizer("LN_BOBYQA", task.search_space(), loose, 1);
    const RunResult r = run_evaluations(optimizer, task, 100000);
    EXPECT_EQ(r.stop_reason, StopReason::converged) << optimizer.outcome();
    EXPECT_LT(r.evaluations, 1000u);
    EXPECT_TRUE(optimizer.outcome() == "XTOL_REACHED" || optimizer.outcome() == "SUCCESS") << optimizer.outcome();
    EXPECT_THROW(optimizer.ask(), std::logic_error);
  }
  {
    NloptParameters limited;
    limited.maxeval = 37;
    NloptOptimizer optimizer("GN_ISRES", task.search_space(), limited, 1);
    const RunResult r = run_evaluations(optimizer, task, 100000);
    EXPECT_EQ(r.stop_reason, StopReason::max_evaluations);
    EXPECT_EQ(r.evaluations, 37u);
    EXPECT_EQ(optimizer.outcome(), "MAXEVAL_REACHED");
  }
}

TEST(NloptOptimizer, DestructionMidRunNeverHangsNorLeaksStacks) {
  const std::vector<std::string> names = registered_nlopt_names();
  const SearchSpace space = SearchSpace::unbounded(4, -3, 3);
  std::vector<std::string> algorithms;
  for (const std::string& name : names) algorithms.push_back(name.substr(6));
  map_first_stacks(algorithms, space);
  const std::size_t mappings_before = memory_mappings();
  for (int i = 0; i < 300; ++i) {
    auto optimizer =
        make(algorithms[static_cast<std::size_t>(i) % algorithms.size()], space, static_cast<std::uint64_t>(i));
    for (int k = 0; k < i % 6 && optimizer->stop_reason() == StopReason::none; ++k) {
      const Population c = optimizer->ask();
      optimizer->tell(c, {c[0].squaredNorm()});
    }
    if (i % 3 == 0) optimizer->ask();  // destroyed with a point asked but not told
  }
  EXPECT_LT(memory_mappings(), mappings_before + kMappingSlack);
}

// Runs 300 evaluations straight, and as 120 + save + load into a fresh optimiser (another seed, to show the
// state carries everything) + 180: the two records must agree bit for bit.
void expect_resume_is_exact(const std::string& algorithm, const Task& task) {
  auto straight = make(algorithm, task.search_space(), 11);
  const RunResult reference = run_evaluations(*straight, task, 300);

  auto first = make(algorithm, task.search_space(), 11);
  const RunResult part = run_evaluations(*first, task, 120);
  const nlohmann::json state = nlohmann::json::parse(first->save_state().dump());
  first.reset();

  auto resumed = make(algorithm, task.search_space(), 999);
  resumed->load_state(state);
  EXPECT_EQ(resumed->evaluations(), part.evaluations);
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = 300;
  options.resume = part;
  const RunResult rest = run(*resumed, task, serial, options);
  EXPECT_TRUE(rest.to_json(false) == reference.to_json(false)) << algorithm;
  nlohmann::json resumed_state = resumed->save_state(), straight_state = straight->save_state();
  resumed_state.erase("seed");  // the constructor's seed, which the loaded state overrides
  straight_state.erase("seed");
  EXPECT_TRUE(resumed_state == straight_state) << algorithm;
  EXPECT_EQ(resumed->stop_reason(), StopReason::none) << algorithm << " stopped: the test proves less";
}

TEST(NloptOptimizer, SaveAndLoadReplayContinuesExactly) {
  // 8-D, so that no local method converges within the 300 evaluations.
  const TestFunction rastrigin = function(TestFunctionKind::rastrigin, 8);
  for (const char* algorithm : {"LN_BOBYQA", "LN_SBPLX", "LN_PRAXIS", "LN_COBYLA", "GN_CRS2_LM", "GN_ISRES", "GN_ESCH",
                                "GN_MLSL_LDS", "GN_DIRECT_L_RAND"})
    expect_resume_is_exact(algorithm, rastrigin);
}

// A checkpoint keeps the replay in an append-only file (StateLog): the state holds only its length, and the
// entries given back resume the run exactly; too few entries, or a changed one, are refused.
TEST(NloptOptimizer, AReplayLogKeptOutsideTheStateResumesExactly) {
  const TestFunction rastrigin = function(TestFunctionKind::rastrigin, 8);
  auto straight = make("GN_CRS2_LM", rastrigin.search_space(), 11);
  const RunResult reference = run_evaluations(*straight, rastrigin, 300);

  auto first = make("GN_CRS2_LM", rastrigin.search_space(), 11);
  auto& first_log = dynamic_cast<StateLog&>(*first);
  first_log.keep_log_outside({});
  const RunResult part = run_evaluations(*first, rastrigin, 120);
  const nlohmann::json state = nlohmann::json::parse(first->save_state().dump());
  EXPECT_EQ(state["state"]["log_length"], 120);
  EXPECT_FALSE(state["state"].contains("fitness"));
  std::vector<std::string> entries;
  for (std::size_t i = 0; i < first_log.log_length(); ++i) entries.push_back(first_log.log_entry(i));
  ASSERT_EQ(entries.size(), 120u);

  auto refused = [&](std::vector<std::string> given, const std::string& words) {
    auto fresh = make("GN_CRS2_LM", rastrigin.search_space(), 11);
    dynamic_cast<StateLog&>(*fresh).keep_log_outside(std::move(given));
    try {
      fresh->load_state(state);
      ADD_FAILURE() << "no StateError for " << words;
    } catch (const StateError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  refused({entries.begin(), entries.end() - 1}, "120 log entries, 119 were read back");
  std::vector<std::string> changed = entries;
  // After CRS2's 90 random initial points (10 (n + 1)), a new best steers every later trial point.
  nlohmann::json entry = nlohmann::json::parse(changed[100]);
  entry[0] = -1e6;
  changed[100] = entry.dump();
  refused(changed, "replay diverged");

  auto resumed = make("GN_CRS2_LM", rastrigin.search_space(), 999);
  dynamic_cast<StateLog&>(*resumed).keep_log_outside(entries);
  resumed->load_state(state);
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = 300;
  options.resume = part;
  const RunResult rest = run(*resumed, rastrigin, serial, options);
  EXPECT_TRUE(rest.to_json(false) == reference.to_json(false));
  EXPECT_EQ(dynamic_cast<StateLog&>(*resumed).log_entry(299), dynamic_cast<StateLog&>(*straight).log_entry(299));
}

TEST(NloptOptimizer, SaveAndLoadOfAFinishedRunKeepsItFinished) {
  const TestFunction task = function(TestFunctionKind::sphere, 2);
  NloptParameters loose;
  loose.xtol_rel = 1e-4;
  NloptOptimizer optimizer("LN_BOBYQA", task.search_space(), loose, 1);
  run_evaluations(optimizer, task, 100000);
  ASSERT_EQ(optimizer.stop_reason(), StopReason::converged);
  NloptOptimizer loaded("LN_BOBYQA", task.search_space(), loose, 1);
  loaded.load_state(optimizer.save_state());
  EXPECT_EQ(loaded.stop_reason(), StopReason::converged);
  EXPECT_EQ(loaded.outcome(), optimizer.outcome());
  EXPECT_EQ(loaded.best().fitness, optimizer.best().fitness);
}

TEST(NloptOptimizer, ReplayDetectsATamperedStateAndOtherParameters) {
  const TestFunction task = function(TestFunctionKind::rastrigin, 3);
  auto optimizer = make("LN_BOBYQA", task.search_space(), 5);
  run_evaluations(*optimizer, task, 60);
  const nlohmann::json state = optimizer->save_state();
  ASSERT_EQ(state["state"]["fitness"].size(), 60u);

  auto expect_state_error = [&](const nlohmann::json& bad, const std::string& words,
                                const nlohmann::json& parameters = nlohmann::json::object()) {
    auto fresh = make("LN_BOBYQA", task.search_space(), 5, parameters);
    try {
      fresh->load_state(bad);
      ADD_FAILURE() << "no StateError for " << words;
    } catch (const StateError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  nlohmann::json other_fitness = state;
  // After BOBYQA's 2n+1 fixed initial points, each point depends on the fitnesses before it.
  other_fitness["state"]["fitness"][10] = 123.0;
  expect_state_error(other_fitness, "replay diverged");
  nlohmann::json other_point = state;
  other_point["state"]["point_hash"][3] = "0123456789abcdef";
  expect_state_error(other_point, "replay diverged");
  nlohmann::json truncated = state;
  truncated["state"]["fitness"].erase(59);
  expect_state_error(truncated, "must agree");
  expect_state_error(state, "other parameters", {{"xtol_rel", 1e-3}});
  nlohmann::json other_algorithm = state;
  other_algorithm["optimizer"] = "nlopt:LN_SBPLX";
  expect_state_error(other_algorithm, "nlopt:LN_SBPLX");
}

TEST(NloptOptimizer, SameSeedSameRunWithSerialAndOpenMpEvaluators) {
  const TestFunction task = function(TestFunctionKind::rastrigin, 4);
  for (const char* algorithm : {"GN_CRS2_LM", "GN_ISRES", "LN_PRAXIS", "LN_SBPLX", "GN_MLSL"}) {
    SerialEvaluator serial;
    OpenMpEvaluator openmp(2);
    auto a = make(algorithm, task.search_space(), 21);
    auto b = make(algorithm, task.search_space(), 21);
    auto c = make(algorithm, task.search_space(), 22);
    const RunResult ra = run_evaluations(*a, task, 400, &serial);
    const RunResult rb = run_evaluations(*b, task, 400, &openmp);
    const RunResult rc = run_evaluations(*c, task, 400, &serial);
    EXPECT_TRUE(ra.to_json(false) == rb.to_json(false)) << algorithm;
    EXPECT_TRUE(ra.to_json(false) != rc.to_json(false)) << algorithm << ": the seed made no difference";
  }
}

// NLopt's random state is thread-local and every run keeps and seeds its own copy of it, so runs on several
// threads at once give what each gives alone (this also catches any other hidden global state in NLopt).
TEST(NloptOptimizer, OptimisersOnSeveralThreadsAtOnceDoNotInterfere) {
  const TestFunction task = function(TestFunctionKind::rastrigin, 3);
  for (const auto& name : registered_nlopt_names()) {
    const std::string algorithm = name.substr(6);
    std::vector<nlohmann::json> alone, together(3);
    for (std::uint64_t seed = 0; seed < 3; ++seed) {
      auto optimizer = make(algorithm, task.search_space(), seed);
      alone.push_back(run_evaluations(*optimizer, task, 250).to_json(false));
    }
    std::vector<std::thread> threads;
    for (std::uint64_t seed = 0; seed < 3; ++seed)
      threads.emplace_back([&, seed] {
        auto optimizer = make(algorithm, task.search_space(), seed);
        together[seed] = run_evaluations(*optimizer, task, 250).to_json(false);
      });
    for (auto& t : threads) t.join();
    for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(together[i] == alone[i]) << name << " seed " << i;
  }
}

// Every NLopt run keeps its own copy of NLopt's thread-local random state, whichever thread steps it: two runs
// stepped in turn on one thread, and moved to a new thread every 40 evaluations, ask for the points each asks
// for alone (the algorithms that draw random numbers; with one shared state the turns would change them).
TEST(NloptOptimizer, RunsSteppedInTurnAndMovedBetweenThreadsAskWhatEachAsksAlone) {
  const TestFunction task = function(TestFunctionKind::rastrigin, 3);
  const auto step = [&task](Optimizer& optimizer, std::vector<Genotype>& asked) {
    if (optimizer.stop_reason() != StopReason::none) return;
    const Population c = optimizer.ask();
    asked.push_back(c[0]);
    optimizer.tell(c, {task.evaluate(c[0], {})});
  };
  for (const char* algorithm : {"GN_CRS2_LM", "GN_ISRES", "GN_ESCH", "GN_MLSL_LDS", "GN_DIRECT_L_RAND", "LN_PRAXIS"}) {
    std::vector<std::vector<Genotype>> alone(2), in_turn(2);
    for (std::uint64_t seed = 0; seed < 2; ++seed) {
      auto optimizer = make(algorithm, task.search_space(), seed);
      for (int k = 0; k < 160; ++k) step(*optimizer, alone[seed]);
    }
    auto a = make(algorithm, task.search_space(), 0);
    auto b = make(algorithm, task.search_space(), 1);
    for (int part = 0; part < 4; ++part) {
      std::thread([&] {
        for (int k = 0; k < 40; ++k) {
          step(*a, in_turn[0]);
          step(*b, in_turn[1]);
        }
      }).join();
    }
    EXPECT_TRUE(in_turn[0] == alone[0]) << algorithm << " seed 0";
    EXPECT_TRUE(in_turn[1] == alone[1]) << algorithm << " seed 1";
    EXPECT_TRUE(alone[0] != alone[1]) << algorithm << ": the seed made no difference";
  }
}

TEST(NloptOptimizer, AgsIsOfferedOnlyWhenBuiltInAndRefusesTooManyDimensions) {
  const std::vector<std::string> all = NloptOptimizer::algorithms();
  const bool has_ags = std::find(all.begin(), all.end(), "GN_AGS") != all.end();
  std::printf("[measured] GN_AGS built into the linked NLopt: %s\n", has_ags ? "yes" : "no");
  // Whether offered or not, a 12-dimensional AGS must fail with a ConfigError (not a crash or a hang).
  EXPECT_THROW(NloptOptimizer("GN_AGS", SearchSpace::unbounded(12, -1, 1), {}, 1), ConfigError);
  if (has_ags) {
    NloptOptimizer ags("GN_AGS", SearchSpace::unbounded(2, -1, 1), {}, 1);
    EXPECT_EQ(ags.ask().size(), 1u);
  }
}

}  // namespace
}  // namespace compctl
