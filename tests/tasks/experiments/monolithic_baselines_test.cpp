#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/tasks/experiments/fitting_experiment.hpp>
#include <compctl/tasks/experiments/monolithic_baselines.hpp>
#include <compctl/tasks/fitting_objective.hpp>
#include <tuple>

#include "../test_es.hpp"

namespace compctl {
namespace {

MonolithicSettings quick(std::uint64_t epochs, double threshold) {
  MonolithicSettings s;
  std::tie(s.learner.optimizer, s.learner.optimizer_parameters) = testing::learning_optimizer();
  s.learner.max_epochs = epochs;
  s.learner.threshold = threshold;
  return s;
}

TEST(MonolithicBaselines, ParameterBudgetsMatchTheCompositionalController) {
  EXPECT_EQ(compositional_parameter_count(56, 7), 7 * 56 + 28);
  EXPECT_EQ(compositional_parameter_count(56, 7), 420);
  const MonolithicSettings defaults;
  EXPECT_EQ(RecurrentNetworkSettings({defaults.sequential_neurons, 1, 1}).parameter_count(), 420);
  EXPECT_EQ(RecurrentNetworkSettings({defaults.selector_neurons, 1 + 7, 1}).parameter_count(), 425);
  // The selector baseline on the seven functions is that network.
  SerialEvaluator evaluator;
  FittingExperiment e;
  const SelectorBaselineResult sel = train_selector_baseline(e.objective(), quick(0, 1000.0), evaluator, 1);
  EXPECT_EQ(sel.parameter_count, 425);
  EXPECT_EQ(sel.network.inputs, 8);
}

TEST(MonolithicBaselines, SelectorInputsAppendAOneHotRow) {
  const FunctionFitting f({"B1", "B2", "T1"});
  const Eigen::MatrixXd x = selector_inputs(f, 1);
  ASSERT_EQ(x.rows(), 4);
  ASSERT_EQ(x.cols(), 100);
  EXPECT_EQ(x.row(0), f.inputs(1).row(0));
  EXPECT_TRUE(x.row(1).isZero(0.0));
  EXPECT_TRUE((x.row(2).array() == 1.0).all());
  EXPECT_TRUE(x.row(3).isZero(0.0));
}

TEST(MonolithicBaselines, SequentialFineTunesAndMeasuresForgetting) {
  const FunctionFitting f({"B1", "B2", "B3"});
  SerialEvaluator evaluator;
  // One epoch per task of the test ES: each task keeps its first sample, a uniform draw from its start box.
  MonolithicSettings s = quick(1, 0.0);
  testing::register_test_es();
  s.learner.optimizer = "test-es";
  s.learner.optimizer_parameters = {{"sigma", 0.1}, {"lambda", 4}};
  s.finetune_radius = 0.05;
  const SequentialBaselineResult one = train_sequential_baseline(f, s, evaluator, 3);
  ASSERT_EQ(one.tasks.size(), 3u);
  EXPECT_EQ(one.parameter_count, 420);
  // The same trial on the first two tasks only gives the weights after task 1 (same seeds).
  const SequentialBaselineResult two = train_sequential_baseline(FunctionFitting({"B1", "B2"}), s, evaluator, 3);
  const Eigen::VectorXd step = one.weights - two.weights;
  EXPECT_LE(step.cwiseAbs().maxCoeff(), 0.05);
  EXPECT_GT(step.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(two.errors.row(1), one.errors.row(1).head(2));
  // Longer runs: the diagonal of the forgetting matrix is each task's own result.
  const SequentialBaselineResult r = train_sequential_baseline(f, quick(40, 0.0), evaluator, 3);
  for (Eigen::Index j = 0; j < 3; ++j) {
    EXPECT_EQ(r.errors(j, j), r.tasks[static_cast<std::size_t>(j)].error);
    EXPECT_EQ(r.tasks[static_cast<std::size_t>(j)].seed, IncrementalLearner::task_seed(3, static_cast<std::size_t>(j)));
  }
  EXPECT_EQ(r.tasks[2].epochs, 40u);
  // After learning B2 on top of B1, the error on B1 changed: the same weights serve both.
  EXPECT_NE(r.errors(1, 0), r.errors(0, 0));
  EXPECT_EQ(r.tasks[0].outputs.cols(), 100);

  OpenMpEvaluator parallel(2);
  EXPECT_EQ(train_sequential_baseline(f, quick(40, 0.0), parallel, 3).to_json(false), r.to_json(false));
}

TEST(MonolithicBaselines, SelectorStopsOnlyWhenEveryTaskIsBelowTheThreshold) {
  const FunctionFitting f({"B1", "T4"});
  SerialEvaluator evaluator;
  // The test ES starts from one sample of [-0.5, 0.5]: near-zero outputs cost about 50 on B1 and 40 on T4,
  // so a threshold of 100 is met at once.
  MonolithicSettings loose = quick(50, 100.0);
  testing::register_test_es();
  loose.learner.optimizer = "test-es";
  loose.learner.optimizer_parameters = {{"sigma", 0.1}, {"lambda", 4}};
  const SelectorBaselineResult easy = train_selector_baseline(f, loose, evaluator, 1);
  EXPECT_TRUE(easy.reached_threshold);
  EXPECT_EQ(easy.training.stop_reason, StopReason::target_reached);
  EXPECT_EQ(easy.training.epochs, 1u);
  // A threshold of 0 is never met: the run uses its epochs (joint default: max_epochs per task).
  const SelectorBaselineResult hard = train_selector_baseline(f, quick(10, 0.0), evaluator, 1);
  EXPECT_FALSE(hard.reached_threshold);
  EXPECT_EQ(hard.training.epochs, 20u);
  EXPECT_EQ(hard.errors.sum(), hard.training.error);
  ASSERT_EQ(hard.outputs.size(), 2u);
  EXPECT_EQ(f.output_loss(1, hard.outputs[1]), hard.errors[1]);
}

TEST(MonolithicBaselines, ForgettingTableComparesTheThreeMethods) {
  const FunctionFitting f({"B1", "B2"});
  SerialEvaluator evaluator;
  LearnerSettings ls = quick(30, 0.0).learner;
  IncrementalLearner learner(ls, evaluator);
  CompositionalController controller;
  const std::vector<TaskResult> comp = learner.learn_tasks(controller, f, RecurrentNetwork(), 4);
  const SequentialBaselineResult seq = train_sequential_baseline(f, quick(30, 0.0), evaluator, 4);
  const SelectorBaselineResult sel = train_selector_baseline(f, quick(30, 0.0), evaluator, 4);
  const ForgettingTable table = forgetting_table(f, controller, comp, seq, sel);
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.tasks, (std::vector<std::string>{"B1", "B2"}));
  EXPECT_EQ(table.rows[0].method, "compositional");
  EXPECT_EQ(table.rows[0].parameters, 2 * 56 + 3);
  EXPECT_EQ(table.rows[0].after_all, table.rows[0].when_learnt);  // nothing forgotten, bit for bit
  EXPECT_EQ(table.rows[1].parameters, 420);
  EXPECT_EQ(table.rows[1].when_learnt[0], seq.errors(0, 0));
  EXPECT_EQ(table.rows[1].after_all[0], seq.errors(1, 0));
  EXPECT_EQ(table.rows[2].parameters, 17 * 3 + 289);
  EXPECT_EQ(table.to_json()["rows"][2]["method"], "selector");
  EXPECT_THROW(forgetting_table(f, controller, {comp[0]}, seq, sel), ConfigError);
}

TEST(MonolithicBaselines, SettingsErrorsNameTheField) {
  auto field_of = [](const nlohmann::json& j) {
    try {
      MonolithicSettings::from_json(j);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field_of({{"finetune_radius", 0.0}}), "baselines.finetune_radius");
  EXPECT_EQ(field_of({{"selector_neurons", 0}}), "baselines.selector_neurons");
  EXPECT_EQ(field_of({{"learner", {{"init_lower", 2.0}}}}), "baselines.learner.init_lower");
  EXPECT_EQ(field_of({{"neurons", 3}}), "baselines.neurons");
  const MonolithicSettings s = quick(7, 0.5);
  EXPECT_EQ(MonolithicSettings::from_json(s.to_json()).to_json(), s.to_json());
}

}  // namespace
}  // namespace compctl
