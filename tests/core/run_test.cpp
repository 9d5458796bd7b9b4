#include <compctl/core/error.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/optimizers/random_search.hpp>
#include <compctl/tasks/test_functions.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

namespace compctl {
namespace {

TestFunction sphere(int n) { return TestFunction(TestFunctionKind::sphere, {.dimension = n}); }

TEST(Run, StopsAtEvaluationBudgetAndRecordsHistory) {
  const TestFunction task = sphere(3);
  RandomSearch optimizer(task.search_space(), {.batch = 10}, 1);
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_evaluations = 95;
  const RunResult r = run(optimizer, task, evaluator, options);
  EXPECT_EQ(r.stop_reason, StopReason::max_evaluations);
  EXPECT_EQ(r.evaluations, 100u);  // the last generation overshoots by less than one population
  EXPECT_EQ(r.generations, 10u);
  ASSERT_EQ(r.history.size(), 10u);
  for (std::size_t g = 1; g < r.history.size(); ++g) EXPECT_LE(r.history[g].best_fitness, r.history[g - 1].best_fitness);
  EXPECT_EQ(r.best.fitness, r.history.back().best_fitness);
  EXPECT_DOUBLE_EQ(r.best.fitness, task.evaluate(r.best.x, {}));
}

TEST(Run, StopsAtTargetAndCountsEvaluationsToIt) {
  const TestFunction task = sphere(1);
  RandomSearch optimizer(task.search_space(), {.batch = 4}, 3);
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_evaluations = 100000;
  options.budget.target = 1e-2;
  const RunResult r = run(optimizer, task, evaluator, options);
  EXPECT_EQ(r.stop_reason, StopReason::target_reached);
  ASSERT_TRUE(r.evaluations_to_target.has_value());
  EXPECT_EQ(*r.evaluations_to_target, r.evaluations);
  EXPECT_LE(r.best.fitness, 1e-2);
}

TEST(Run, CallbackCanStopAndSeesEveryGeneration) {
  const TestFunction task = sphere(2);
  RandomSearch optimizer(task.search_space(), {}, 1);
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_generations = 50;
  int seen = 0;
  options.callbacks.push_back([&](const GenerationRecord& rec, const Optimizer&) {
    ++seen;
    return rec.generation < 7;
  });
  const RunResult r = run(optimizer, task, evaluator, options);
  EXPECT_EQ(r.stop_reason, StopReason::callback);
  EXPECT_EQ(seen, 7);
  EXPECT_EQ(r.generations, 7u);
}

// A stop request without a signal: the state callbacks see the generation it stops after (stop_reason
// interrupted), run() throws Interrupted there, and a resume from that state ends as the uninterrupted run.
TEST(Run, StopRequestEndsAtTheGenerationBoundaryAndTheResumeEqualsTheUninterruptedRun) {
  const TestFunction task = sphere(3);
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_generations = 30;
  RandomSearch reference_optimizer(task.search_space(), {.batch = 6}, 5);
  const RunResult reference = run(reference_optimizer, task, evaluator, options);

  RandomSearch optimizer(task.search_space(), {.batch = 6}, 5);
  RunOptions stopping = options;
  std::optional<RunResult> saved;
  nlohmann::json saved_state;
  stopping.state_callbacks.push_back([&](const RunResult& so_far, const Optimizer& o) {
    if (so_far.generations == 11) request_stop();
    if (so_far.stop_reason == StopReason::interrupted) {
      saved = so_far;
      saved_state = o.save_state();
    }
  });
  EXPECT_THROW(run(optimizer, task, evaluator, stopping), Interrupted);
  EXPECT_TRUE(stop_requested());
  clear_stop_request();
  ASSERT_TRUE(saved.has_value());
  EXPECT_EQ(saved->generations, 12u);  // asked during generation 11's callbacks: the next boundary

  RandomSearch resumed_optimizer(task.search_space(), {.batch = 6}, 5);
  resumed_optimizer.load_state(saved_state);
  RunOptions resume = options;
  resume.resume = saved;
  const RunResult resumed = run(resumed_optimizer, task, evaluator, resume);
  EXPECT_EQ(resumed.to_json(false).dump(), reference.to_json(false).dump());
}

TEST(Run, RejectsRunWithoutBudgetAndMismatchedDimension) {
  const TestFunction task = sphere(2);
  RandomSearch optimizer(task.search_space(), {}, 1);
  SerialEvaluator evaluator;
  EXPECT_THROW(run(optimizer, task, evaluator, RunOptions{}), ConfigError);
  RandomSearch other(sphere(3).search_space(), {}, 1);
  RunOptions options;
  options.budget.max_generations = 1;
  EXPECT_THROW(run(other, task, evaluator, options), ConfigError);
}

class NanTask : public Task {
 public:
  std::string name() const override { return "nan-half"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(2, -1, 1); }
  double evaluate(const Genotype& x, const EvalContext&) const override {
    if (x[0] > 0) return std::nan("");
    if (x[1] > 0.5) return -INFINITY;  // an infinitely "good" value is as untrustworthy as NaN
    return x.squaredNorm();
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<NanTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

TEST(Run, NonFiniteFitnessIsWorstAndCounted) {
  NanTask task;
  RandomSearch optimizer(task.search_space(), {.batch = 20}, 5);
  OpenMpEvaluator evaluator(2);
  RunOptions options;
  options.budget.max_generations = 20;
  const RunResult r = run(optimizer, task, evaluator, options);
  EXPECT_GT(r.non_finite, 150u);  // about 5/8 of 400
  EXPECT_LT(r.non_finite, 350u);
  EXPECT_TRUE(std::isfinite(r.best.fitness));
  EXPECT_LE(r.best.x[0], 0.0);
  for (const auto& rec : r.history) EXPECT_TRUE(std::isfinite(rec.generation_median));
}

class ThrowingTask : public NanTask {
 public:
  double evaluate(const Genotype& x, const EvalContext& c) const override {
    if (c.generation == 2 && c.index == 3) throw std::domain_error("simulator exploded");
    return x.squaredNorm();
  }
};

TEST(Run, ThrowingTaskStopsTheRunWithIndexAndMessage) {
  ThrowingTask task;
  RandomSearch optimizer(task.search_space(), {.batch = 8}, 5);
  OpenMpEvaluator evaluator(2);
  RunOptions options;
  options.budget.max_generations = 10;
  try {
    run(optimizer, task, evaluator, options);
    FAIL();
  } catch (const EvaluationError& e) {
    EXPECT_EQ(e.index(), 3u);
    EXPECT_EQ(e.original_message(), "simulator exploded");
  }
  EXPECT_EQ(optimizer.evaluations(), 16u);  // the failed generation was not told
}

TEST(Run, ResultJsonRoundTrips) {
  const TestFunction task = sphere(2);
  RandomSearch optimizer(task.search_space(), {}, 1);
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_generations = 3;
  options.budget.target = 1e-12;
  const RunResult r = run(optimizer, task, evaluator, options);
  const RunResult back = RunResult::from_json(nlohmann::json::parse(r.to_json().dump()));
  EXPECT_EQ(back.to_json(), r.to_json());
  EXPECT_FALSE(r.to_json(false).contains("seconds"));
}

}  // namespace
}  // namespace compctl
