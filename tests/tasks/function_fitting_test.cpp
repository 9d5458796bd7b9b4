#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/experiments/fitting_experiment.hpp>
#include <compctl/tasks/experiments/fitting_results.hpp>
#include <compctl/tasks/experiments/fitting_scenario.hpp>
#include <compctl/tasks/experiments/fitting_trials.hpp>
#include <compctl/tasks/fit_task.hpp>
#include <compctl/tasks/fitting_objective.hpp>
#include <compctl/tasks/registry.hpp>
#include <filesystem>
#include <numbers>
#include <tuple>

#include "../angles.hpp"
#include "test_es.hpp"

namespace compctl {
namespace {

using test::kPi;

FittingExperiment quick_experiment(std::uint64_t epochs) {
  FittingExperiment e;
  std::tie(e.learner.optimizer, e.learner.optimizer_parameters) = testing::learning_optimizer();
  e.learner.max_epochs = epochs;
  return e;
}

TEST(FittingTargets, Table1Values) {
  EXPECT_EQ(fitting_target("B1").f(kPi / 2), 1.0);
  EXPECT_NEAR(fitting_target("B2").f(kPi / 4), 1.0, 1e-15);
  EXPECT_NEAR(fitting_target("B3").f(kPi / 6), 1.0, 1e-15);
  EXPECT_EQ(fitting_target("T1").f(0.0), 0.5);                                    // cos 0 / 2 + sin 0 / 2
  EXPECT_NEAR(fitting_target("T2").f(kPi / 6), 0.125, 1e-15);                     // (1/2)^3: the power of the sine
  EXPECT_NEAR(fitting_target("T2-cubed-argument").f(2.0), std::sin(8.0), 1e-15);  // the sine of the power
  EXPECT_NEAR(fitting_target("T3").f(kPi / 3), 1.0 / (1.0 + std::exp(-20.0)) - 0.5, 1e-15);  // sin(pi/2) = 1
  EXPECT_NEAR(fitting_target("T3").f(-kPi / 6), 0.0, 1e-15);
  EXPECT_NEAR(fitting_target("T4").f(kPi / 2), 8.0 / (kPi * kPi) * (1.0 + 1.0 / 9.0 + 1.0 / 25.0), 1e-15);
  ASSERT_EQ(fitting_targets().size(), 8u);
  EXPECT_EQ(basis_names(), (std::vector<std::string>{"B1", "B2", "B3"}));
  EXPECT_EQ(target_names(), (std::vector<std::string>{"T1", "T2", "T3", "T4"}));
  try {
    fitting_target("T5");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "target");
  }
}

TEST(FunctionFitting, SamplesTwoPeriodsOfTheCosine) {
  const FunctionFitting f({"B1", "T4"});
  ASSERT_EQ(f.phases().size(), 100);
  EXPECT_EQ(f.phases()[0], 0.0);
  EXPECT_NEAR(f.phases()[50], 2.0 * kPi, 1e-14);
  EXPECT_NEAR(f.phases()[99], 99.0 * 2.0 * kPi / 50.0, 1e-13);
  ASSERT_EQ(f.inputs(1).rows(), 1);
  for (int t = 0; t < 100; ++t) EXPECT_EQ(f.inputs(0)(0, t), std::cos(f.phases()[t]));
  EXPECT_EQ(f.target(1)[10], fitting_target("T4").f(f.phases()[10]));
  // The loss is the sum of squared errors: zero on the target itself, sum y^2 (= 50 for sin over two
  // whole periods of 50 samples) on zeros, and an offset of 0.1 costs 100 * 0.01.
  EXPECT_EQ(f.output_loss(1, f.target(1).transpose()), 0.0);
  EXPECT_NEAR(f.output_loss(0, Eigen::MatrixXd::Zero(1, 100)), 50.0, 1e-12);
  EXPECT_NEAR(f.output_loss(0, (f.target(0).array() + 0.1).matrix().transpose()), 1.0, 1e-12);
  EXPECT_THROW(f.output_loss(0, Eigen::MatrixXd::Zero(1, 99)), ConfigError);
  EXPECT_THROW(f.target(2), ConfigError);
  EXPECT_THROW(FunctionFitting({}), ConfigError);
  EXPECT_THROW(FunctionFitting({"B1"}, {.steps = 0}), ConfigError);
  const FunctionFitting other({"B1"}, {.steps = 20, .period = 10});
  EXPECT_NEAR(other.phases()[10], 2.0 * kPi, 1e-14);
}

TEST(FittingScenarios, ScratchAndPretrainedShareTrialSeedsAndBasisRuns) {
  FittingExperiment e = quick_experiment(30);
  e.scratch_basis = true;
  SerialEvaluator evaluator;
  const ScenarioResult scratch = fit_scratch(e, evaluator, 7);
  const ScenarioResult pretrained = fit_pretrained(e, evaluator, 7);
  ASSERT_EQ(scratch.tasks.size(), 7u);
  ASSERT_EQ(scratch.controllers.size(), 7u);
  ASSERT_EQ(pretrained.tasks.size(), 7u);
  ASSERT_EQ(pretrained.controllers.size(), 1u);
  EXPECT_EQ(pretrained.controllers[0].task_count(), 7u);
  for (std::size_t j = 0; j < 7; ++j) {
    EXPECT_EQ(scratch.tasks[j].seed, IncrementalLearner::task_seed(7, j));
    EXPECT_EQ(pretrained.tasks[j].seed, scratch.tasks[j].seed);
    EXPECT_EQ(scratch.tasks[j].row, 0u);
    EXPECT_EQ(pretrained.tasks[j].row, j);
    EXPECT_EQ(scratch.controllers[j].task_count(), 1u);
    EXPECT_EQ(scratch.tasks[j].name, pretrained.tasks[j].name);
  }
  // B1 is learnt on an empty controller in both scenarios: the same run, bit for bit.
  EXPECT_EQ(scratch.tasks[0].to_json(false), pretrained.tasks[0].to_json(false));
  EXPECT_NE(scratch.tasks[3].to_json(false), pretrained.tasks[3].to_json(false));
  EXPECT_EQ(pretrained.tasks[6].gating_weights.size(), 7);

  // Without scratch_basis the scratch scenario learns the targets only.
  e.scratch_basis = false;
  const ScenarioResult targets_only = fit_scratch(e, evaluator, 7);
  ASSERT_EQ(targets_only.tasks.size(), 4u);
  EXPECT_EQ(targets_only.tasks[0].name, "T1");
  EXPECT_EQ(targets_only.tasks[0].to_json(false), scratch.tasks[3].to_json(false));
}

TEST(FittingScenarios, SummaryAveragesEpochsAndGatingOverTrials) {
  const FittingExperiment e = quick_experiment(15);
  const std::vector<ScenarioResult> trials = fit_trials(e, "pretrained", {1, 2, 3}, 1);
  const nlohmann::json s = fitting_summary(trials)["pretrained"];
  for (std::size_t j = 0; j < 7; ++j) {
    const std::string name = s["order"][j];
    double sum = 0.0, error = 0.0;
    int reached = 0;
    for (const auto& t : trials) {
      sum += static_cast<double>(t.tasks[j].epochs);
      error += t.tasks[j].error;
      reached += t.tasks[j].reached_threshold;
    }
    EXPECT_DOUBLE_EQ(s["functions"][name]["epochs"]["mean"].get<double>(), sum / 3.0) << name;
    EXPECT_DOUBLE_EQ(s["functions"][name]["error"]["mean"].get<double>(), error / 3.0) << name;
    EXPECT_EQ(s["functions"][name]["reached"], reached);
  }
  const Eigen::MatrixXd gating = matrix_from_json(s["gating"], "gating");
  const Eigen::MatrixXd expected = (trials[0].controllers[0].gating_table() + trials[1].controllers[0].gating_table() +
                                    trials[2].controllers[0].gating_table()) /
                                   3.0;
  EXPECT_TRUE(gating.isApprox(expected, 1e-14));
}

TEST(FittingScenarios, ParallelTrialsGiveTheSerialResults) {
  const FittingExperiment e = quick_experiment(20);
  const std::vector<std::uint64_t> seeds = {1, 2, 3};
  const std::vector<ScenarioResult> parallel = fit_trials(e, "pretrained", seeds, 2);
  ASSERT_EQ(parallel.size(), 3u);
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    SerialEvaluator evaluator;
    EXPECT_EQ(parallel[i].to_json(false), fit_pretrained(e, evaluator, seeds[i]).to_json(false)) << "seed " << seeds[i];
  }
  EXPECT_NE(parallel[0].to_json(false), parallel[1].to_json(false));
  std::atomic<int> calls{0};
  const auto stopped =
      fit_trials(e, "scratch", {5}, 2,
                 [&](std::uint64_t seed, std::size_t, std::size_t, const GenerationRecord& r, const Optimizer&) {
                   EXPECT_EQ(seed, 5u);
                   ++calls;
                   return r.generation < 3;
                 });
  ASSERT_EQ(stopped[0].tasks.size(), 1u);
  EXPECT_EQ(stopped[0].tasks[0].epochs, 3u);
  EXPECT_EQ(calls.load(), 3);
  EXPECT_THROW(fit_trials(e, "both", seeds, 2), ConfigError);
  EXPECT_THROW(fit_trials(e, "scratch", seeds, 0), ConfigError);
  FittingExperiment unknown = e;
  unknown.learner.optimizer = "no-such";
  EXPECT_THROW(fit_trials(unknown, "scratch", seeds, 2), ConfigError);
}

TEST(FittingScenarios, ResultsFileDescribesEverySetting) {
  FittingExperiment e = quick_experiment(5);
  e.basis = {"B1"};
  e.targets = {"T2-cubed-argument"};
  SerialEvaluator evaluator;
  const nlohmann::json j = fitting_results_json(e, {fit_scratch(e, evaluator, 1), fit_pretrained(e, evaluator, 1)});
  EXPECT_EQ(j["experiment"]["learner"]["threshold"], 0.9);
  EXPECT_EQ(j["experiment"]["learner"]["max_epochs"], 5);
  EXPECT_EQ(j["experiment"]["learner"]["init_lower"], -0.5);
  EXPECT_EQ(j["experiment"]["learner"]["upper"], "inf");
  EXPECT_EQ(j["experiment"]["network_parameters"], 56);
  EXPECT_EQ(j["experiment"]["tau"], 4.0);
  EXPECT_EQ(j["experiment"]["samples"]["steps"], 100);
  EXPECT_EQ(j["objective"]["formulas"][1], "sin(x^3)");
  EXPECT_EQ(j["targets"]["B1"].size(), 100u);
  ASSERT_EQ(j["trials"].size(), 2u);
  EXPECT_EQ(j["trials"][1]["scenario"], "pretrained");
  EXPECT_EQ(j["trials"][1]["tasks"][1]["outputs"][0].size(), 100u);
  const nlohmann::json& summary = j["summary"];
  EXPECT_EQ(summary["scratch"]["order"], nlohmann::json({"T2-cubed-argument"}));
  EXPECT_EQ(summary["pretrained"]["order"], nlohmann::json({"B1", "T2-cubed-argument"}));
  EXPECT_EQ(summary["pretrained"]["functions"]["B1"]["trials"], 1);
  EXPECT_EQ(summary["pretrained"]["functions"]["B1"]["epochs"]["max"], j["trials"][1]["tasks"][0]["epochs"]);
  EXPECT_EQ(summary["pretrained"]["gating"].size(), 2u);
  // The experiment settings read back.
  EXPECT_EQ(FittingExperiment::from_json(j["experiment"]).to_json(), e.to_json());
  try {
    FittingExperiment::from_json({{"network", {{"inputs", 2}}}});
    FAIL();
  } catch (const ConfigError& err) {
    EXPECT_EQ(err.field(), "fitting.network.inputs");
  }
  EXPECT_THROW(FittingExperiment::from_json({{"targets", {"T9"}}}), ConfigError);
  EXPECT_THROW(FittingExperiment::from_json({{"trials", 25}}), ConfigError);
}

TEST(FitTask, RegisteredFromScratchAndOnTopOfASavedBasis) {
  const auto scratch = make_task("fit:B1", {});
  EXPECT_EQ(scratch->dimension(), 57);
  EXPECT_EQ(scratch->name(), "fit:B1");
  EXPECT_EQ(task_from_description(scratch->describe())->describe(), scratch->describe());
  EXPECT_FALSE(scratch->search_space().has_bounds());
  // Any optimiser of the registry runs on it through the ordinary run loop.
  auto optimizer = make_optimizer("random-search", scratch->search_space(), {{"batch", 8}}, 1);
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_generations = 3;
  const RunResult r = run(*optimizer, *scratch, evaluator, options);
  EXPECT_EQ(r.evaluations, 24u);
  EXPECT_GT(r.best.fitness, 0.0);

  // A saved basis of three rows: fit:T4 then trains row 3, genotype 56 + 4.
  FittingExperiment e = quick_experiment(10);
  e.targets = {};
  const ScenarioResult basis = fit_pretrained(e, evaluator, 2);
  const std::string path = (std::filesystem::temp_directory_path() / "compctl_fit_basis_test.json").string();
  basis.controllers[0].save(path);
  const auto t4 = make_task("fit:T4", {{"pretrained", path}, {"lower", -5}, {"upper", 5}});
  ASSERT_EQ(t4->dimension(), 60);
  EXPECT_EQ(t4->search_space().upper[0], 5.0);
  const auto& inner = dynamic_cast<const FitTask&>(*t4).incremental_task();
  EXPECT_EQ(inner.row(), 3u);
  Genotype x = Genotype::Constant(60, 0.1);
  const CompositionalController decoded = inner.decode(x);
  EXPECT_EQ(t4->evaluate(x, {}), FunctionFitting({"T4"}).loss(decoded, 3, 0));
  EXPECT_EQ(decoded.sub_controller(1).parameters(), basis.controllers[0].sub_controller(1).parameters());
  EXPECT_EQ(task_from_description(t4->describe())->evaluate(x, {}), t4->evaluate(x, {}));
  std::filesystem::remove(path);

  auto field_of = [](const std::string& name, const nlohmann::json& settings) {
    try {
      make_task(name, settings);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field_of("fit:T4", {{"pretrained", path}, {"tau", 2.0}}), "fit:T4.tau");
  EXPECT_EQ(field_of("fit:T4", {{"pretrained", path}}), "file");  // removed above
  EXPECT_EQ(field_of("fit:T1", {{"network", {{"neurons", 0}}}}), "fit:T1.network.neurons");
  EXPECT_EQ(field_of("fit:T1", {{"init_upper", -1.0}}), "fit:T1.init_lower");
  EXPECT_EQ(field_of("fit:T1", {{"threshold", 1.0}}), "fit:T1.threshold");
  EXPECT_EQ(field_of("fit:T9", {}), "task");
}

}  // namespace
}  // namespace compctl
