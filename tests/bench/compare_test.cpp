// compare() as a library call (bench/studies/compare.hpp): the comparison study without the program.
#include <gtest/gtest.h>

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/units.hpp>
#include <compctl/studies/compare.hpp>
#include <compctl/studies/units.hpp>
#include <compctl/tasks/registry.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_test_support.hpp"

namespace compctl {
namespace {

const nlohmann::json kTinyFit = {{"samples", {{"steps", 10}, {"period", 5}}}, {"basis_learner", {{"max_epochs", 4}}}};
const nlohmann::json kTinySnake = {{"episode", {{"control_steps", 5}}}, {"basis_learner", {{"max_evaluations", 12}}}};

using compctl_cli_test::runs_without_timings;

CompareSpec small_spec(const std::string& task, const nlohmann::json& settings) {
  CompareSpec spec;
  spec.family = make_task_family(task, settings);
  spec.trials = 3;
  spec.limits = Budget{};
  spec.limits->max_evaluations = 400;
  return spec;
}

TEST(Compare, FitIsTheSameBitForBitForOneAndTwoThreadsAndMeasuresTheError) {
  CompareSpec spec = small_spec("fit:T4", kTinyFit);
  spec.optimizers = {"cma-es", "nlopt:GN_CRS2_LM"};
  std::map<std::uint64_t, std::string> bases;
  std::vector<std::string> lines;
  CompareCallbacks callbacks;
  callbacks.basis = [&](std::uint64_t seed, const nlohmann::json& basis) { bases[seed] = basis.dump(); };
  callbacks.line = [&](const std::string& text) { lines.push_back(text); };
  SerialEvaluator serial;
  OpenMpEvaluator two(2);
  const CompareResult a = compare(spec, serial, callbacks);
  const CompareResult b = compare(spec, two);
  EXPECT_EQ(runs_without_timings(a.to_json()).dump(), runs_without_timings(b.to_json()).dump());
  EXPECT_EQ(a.plan.measure.kind, ProblemMeasure::error);
  EXPECT_EQ(a.plan.measure.target, 0.9);
  EXPECT_EQ(a.plan.budget.max_evaluations, 400u);
  EXPECT_TRUE(a.plan.compositional);
  ASSERT_EQ(a.runs.size(), 6u);
  ASSERT_EQ(bases.size(), 3u);  // one basis per trial seed, trained once for both optimisers
  EXPECT_NE(bases[1], bases[2]);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.front().rfind("basis for seed 1: B1", 0), 0u) << lines.front();
  EXPECT_EQ(lines.back(), "compare: 6 runs done");
  ASSERT_EQ(a.bases.size(), 3u);
  EXPECT_EQ(a.basis_tasks, 18u);
  for (const auto& run : a.runs) {
    const bool success = run.result.best.fitness <= 0.9;
    EXPECT_EQ(a.plan.measure.success(run.result), success);
    if (success) {
      EXPECT_EQ(a.plan.measure.epochs_to_target(run.result), run.result.generations);
    }
  }
  const nlohmann::json j = a.to_json();
  EXPECT_EQ(j["settings"]["measure"]["name"], "error");
  EXPECT_EQ(j["runs"][0]["basis"], "basis/seed-1.json");
  EXPECT_NE(a.summary_csv().find("epochs_median"), std::string::npos);
  EXPECT_NE(a.table().find("epochs q1"), std::string::npos);
  EXPECT_NE(a.headline().find("basis tasks reached their threshold"), std::string::npos);
  EXPECT_EQ(a.figure().width, 1500);
}

TEST(Compare, SnakeMeasuresTheRewardAgainstATargetInRewardUnits) {
  CompareSpec spec = small_spec("snake:left", kTinySnake);
  spec.optimizers = {"rbm-es", "cma-es"};
  spec.trials = 2;
  spec.limits->max_evaluations = 30;
  spec.target = 1.0;
  SerialEvaluator evaluator;
  const CompareResult result = compare(spec, evaluator);
  EXPECT_EQ(result.plan.measure.kind, ProblemMeasure::reward);
  EXPECT_EQ(result.plan.measure.target, 1.0);
  EXPECT_FALSE(result.plan.budget.target.has_value());  // a reward target does not stop a run
  int successes = 0;
  for (const auto& run : result.runs) {
    EXPECT_EQ(result.plan.measure.success(run.result), -run.result.best.fitness >= 1.0);
    EXPECT_GE(run.result.evaluations, 30u);
    successes += result.plan.measure.success(run.result) && run.optimizer == "rbm-es";
  }
  ASSERT_EQ(result.summaries.size(), 2u);
  EXPECT_EQ(result.summaries[0].successes, successes);
  EXPECT_NE(result.table().find("reward q1"), std::string::npos);
  EXPECT_NE(result.trials_csv().find(",reward\n"), std::string::npos);
}

TEST(Compare, PlainTaskCountsSuccessesAtTheTargetAndDefaultsToTheKnownOptimum) {
  CompareSpec spec;
  spec.family = make_task_family("sphere", {{"dimension", 2}});
  spec.optimizers = {"random-search"};
  spec.trials = 4;
  spec.target = 1e-2;
  SerialEvaluator evaluator;
  const CompareResult result = compare(spec, evaluator);
  EXPECT_EQ(result.plan.budget.max_evaluations, 20000u);  // 10000 x dimension
  EXPECT_EQ(result.plan.budget_rule, "10000 x dimension evaluations (compare's default)");
  ASSERT_EQ(result.runs.size(), 4u);
  int successes = 0;
  for (const auto& run : result.runs) successes += run.result.best.fitness <= 1e-2;
  EXPECT_GT(successes, 0);
  EXPECT_EQ(result.summaries.at(0).successes, successes);
  EXPECT_EQ(result.summaries.at(0).trials, 4);
  const std::string csv = result.trials_csv();
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // the header and one line per trial

  spec.target.reset();
  EXPECT_EQ(plan_compare(spec).measure.target, 1e-8);  // the sphere's optimum 0 + 1e-8
}

TEST(Compare, DefaultBudgetsAreThePapers) {
  CompareSpec spec;
  spec.family = make_task_family("snake:straight", {{"episode", {{"control_steps", 3}}}});
  const ComparePlan plan = plan_compare(spec);
  EXPECT_EQ(plan.budget.max_evaluations, 600u);
  EXPECT_NE(plan.budget_rule.find("600 episodes"), std::string::npos) << plan.budget_rule;
}

TEST(Compare, FinishedRunsAreKeptAndTheRestRunToTheSameBits) {
  CompareSpec spec;
  spec.family = make_task_family("rastrigin", {{"dimension", 4}});
  spec.optimizers = {"cma-es", "rbm-es"};
  spec.trials = 2;
  spec.limits = Budget{};
  spec.limits->max_evaluations = 2000;
  SerialEvaluator evaluator;
  const CompareResult whole = compare(spec, evaluator);
  spec.finished.assign(whole.runs.begin(), whole.runs.begin() + 3);
  int ran = 0;
  CompareCallbacks callbacks;
  callbacks.finished = [&](const CompareRun&) { ++ran; };
  const CompareResult resumed = compare(spec, evaluator, callbacks);
  EXPECT_EQ(ran, 1);
  EXPECT_EQ(runs_without_timings(resumed.to_json()).dump(), runs_without_timings(whole.to_json()).dump());
}

TEST(Compare, BadSpecsThrowBeforeAnyRun) {
  CompareSpec spec;
  spec.family = make_task_family("sphere", {{"dimension", 2}});
  spec.optimizers = {"cma-es", "nope"};
  EXPECT_THROW(plan_compare(spec), ConfigError);
  spec.optimizers = {"cma-es"};
  spec.optimizer_parameters = {{"cma-es", {{"popsize", -3}}}};
  EXPECT_THROW(plan_compare(spec), ConfigError);
  spec.optimizer_parameters = {{"popsize", 20}};  // not keyed by optimiser
  EXPECT_THROW(plan_compare(spec), ConfigError);
  spec.optimizer_parameters = {{"cmaes", {{"popsize", 20}}}};  // misspelt
  try {
    plan_compare(spec);
    ADD_FAILURE() << "a misspelt optimiser in the parameters was ignored";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "optimizer_params.cmaes");
  }
  spec.optimizer_parameters = nlohmann::json::object();
  spec.optimizers = {"cma-es", "random-search", "cma-es"};  // its trials would count twice
  EXPECT_THROW(plan_compare(spec), ConfigError);
  spec.optimizers = {};
  EXPECT_THROW(plan_compare(spec), ConfigError);
  spec.optimizers = {"cma-es"};
  spec.trials = 0;
  EXPECT_THROW(plan_compare(spec), ConfigError);
  spec.trials = 2;
  spec.finished = {{"cma-es", 1, 2, {}}};  // in any order: runs spread over MPI ranks finish in any order
  EXPECT_NO_THROW(plan_compare(spec));
  spec.finished = {{"cma-es", 1, 2, {}}, {"cma-es", 1, 2, {}}};  // twice
  EXPECT_THROW(plan_compare(spec), StateError);
  spec.finished = {{"cma-es", 1, 7, {}}};  // trial 1's seed is 2
  EXPECT_THROW(plan_compare(spec), StateError);
  spec.finished = {{"cma-es", 2, 3, {}}};  // there are 2 trials
  EXPECT_THROW(plan_compare(spec), StateError);
}

// The trial seeds as units of work (what MPI ranks run, here on threads): the same runs and bases as run in
// turn, also when resumed from runs finished out of order; a family without a recipe is refused.
TEST(Compare, TrialsAsUnitsGiveTheSameRunsAndBases) {
  CompareSpec spec = small_spec("fit:T4", kTinyFit);
  spec.optimizers = {"cma-es", "random-search"};
  SerialEvaluator serial;
  const CompareResult in_turn = compare(spec, serial);
  ThreadUnitExecutor units(run_study_unit, 2);
  std::vector<std::string> finished;
  CompareCallbacks callbacks;
  callbacks.finished = [&](const CompareRun& r) { finished.push_back(r.optimizer + std::to_string(r.trial)); };
  const CompareResult as_units = compare(spec, serial, callbacks, &units);
  EXPECT_EQ(runs_without_timings(as_units.to_json()).dump(), runs_without_timings(in_turn.to_json()).dump());
  EXPECT_EQ(as_units.to_json()["bases"].dump(), in_turn.to_json()["bases"].dump());
  EXPECT_EQ(as_units.evaluator["name"], "threads");
  EXPECT_EQ(finished.size(), 6u);

  spec.finished = {in_turn.runs[4], in_turn.runs[0]};  // random-search trial 1, cma-es trial 0
  finished.clear();
  const CompareResult resumed = compare(spec, serial, callbacks, &units);
  EXPECT_EQ(finished.size(), 4u);
  EXPECT_EQ(runs_without_timings(resumed.to_json()).dump(), runs_without_timings(in_turn.to_json()).dump());

  spec.finished.clear();
  spec.family = std::make_shared<PlainTaskFamily>(make_task("sphere", {{"dimension", 2}}));
  EXPECT_THROW(compare(spec, serial, {}, &units), ConfigError);
}

}  // namespace
}  // namespace compctl
