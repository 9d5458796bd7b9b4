#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>
#include <compctl/tasks/fitting_objective.hpp>
#include <span>
#include <tuple>

#include "../random_basis.hpp"
#include "../test_es.hpp"

namespace compctl {
namespace {

// The learning tests train with testing::learning_optimizer() (the test-only ES until cma-es is merged).
LearnerSettings quick_settings(std::uint64_t epochs, double threshold) {
  LearnerSettings s;
  std::tie(s.optimizer, s.optimizer_parameters) = testing::learning_optimizer();
  s.max_epochs = epochs;
  s.threshold = threshold;
  return s;
}

Genotype random_genotype(Eigen::Index n, std::uint64_t seed, double scale) {
  Rng rng(seed);
  Genotype x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = rng.uniform(-scale, scale);
  return x;
}

TEST(IncrementalTask, GenotypeIsNewSubControllerThenGatingRow) {
  LearnerSettings s;
  s.init_lower = -0.5;
  s.init_upper = 0.5;
  s.gating_init_lower = -0.25;
  s.gating_init_upper = 0.25;
  s.lower = -5.0;
  s.upper = 5.0;
  s.gating_lower = -10.0;
  s.gating_upper = 10.0;
  const FunctionFitting objective({"B1", "B2", "B3", "T4"});
  const IncrementalTask task(testing::random_basis(3, 17), objective, 3, RecurrentNetwork(), s);
  EXPECT_EQ(task.row(), 3u);
  EXPECT_EQ(task.name(), "incremental:T4");
  const SearchSpace space = task.search_space();
  ASSERT_EQ(space.dimension(), 56 + 4);
  EXPECT_EQ(space.init_lower.head(56), Eigen::VectorXd::Constant(56, -0.5));
  EXPECT_EQ(space.init_upper.tail(4), Eigen::VectorXd::Constant(4, 0.25));
  EXPECT_EQ(space.lower.head(56), Eigen::VectorXd::Constant(56, -5.0));
  EXPECT_EQ(space.upper.tail(4), Eigen::VectorXd::Constant(4, 10.0));
  EXPECT_NO_THROW(space.validate());

  const Genotype x = random_genotype(60, 1, 0.5);
  const CompositionalController c = task.decode(x);
  ASSERT_EQ(c.task_count(), 4u);
  EXPECT_EQ(c.sub_controller(3).parameters(), x.head(56));
  EXPECT_EQ(c.gating_coefficients(3), x.tail(4));
  EXPECT_EQ(c.task_name(3), "T4");
  EXPECT_THROW(task.evaluate(Genotype::Zero(59), {}), std::invalid_argument);
  // Unbounded by default: the initial region is where the search starts, not a wall.
  EXPECT_FALSE(IncrementalTask(CompositionalController(), objective, 0, RecurrentNetwork(), LearnerSettings{})
                   .search_space()
                   .has_bounds());
}

TEST(IncrementalTask, CachedFastPathEqualsDecodingBitForBit) {
  const FunctionFitting objective({"B1", "B2", "B3", "T4"});
  for (std::size_t rows : {0u, 1u, 3u}) {
    const IncrementalTask task(testing::random_basis(rows, 17), objective, 3, RecurrentNetwork(), LearnerSettings{});
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const Genotype x = random_genotype(task.dimension(), seed, seed <= 10 ? 0.5 : 4.0);
      const double fast = task.evaluate(x, {});
      EXPECT_EQ(fast, task.evaluate_by_decoding(x)) << "rows " << rows << ", seed " << seed;
      EXPECT_EQ(fast, objective.loss(task.decode(x), rows, 3));
      EXPECT_GT(fast, 0.0);
    }
  }
}

// evaluate_batch() (the networks run eight at a time) gives evaluate()'s bits, for full and short batches.
TEST(IncrementalTask, BatchEqualsOneByOneBitForBit) {
  const FunctionFitting objective({"B1", "B2", "B3", "T4"});
  for (std::size_t rows : {0u, 3u}) {
    const IncrementalTask task(testing::random_basis(rows, 17), objective, 3, RecurrentNetwork(), LearnerSettings{});
    Population pop;
    for (std::uint64_t seed = 1; seed <= 19; ++seed)
      pop.push_back(random_genotype(task.dimension(), seed, seed % 2 == 0 ? 0.5 : 4.0));
    for (std::size_t count : {std::size_t{1}, std::size_t{8}, std::size_t{11}, pop.size()}) {
      std::vector<double> fitness(count);
      task.evaluate_batch(std::span<const Genotype>(pop).first(count), {}, fitness);
      for (std::size_t c = 0; c < count; ++c)
        EXPECT_EQ(fitness[c], task.evaluate(pop[c], {})) << "rows " << rows << ", count " << count << ", " << c;
    }
    pop[4] = Genotype::Zero(task.dimension() - 1);
    std::vector<double> fitness(pop.size());
    EXPECT_THROW(task.evaluate_batch(pop, {}, fitness), std::invalid_argument);
  }
}

TEST(IncrementalLearner, LearnsB1ToThePapersThresholdEndToEnd) {
  SerialEvaluator evaluator;
  IncrementalLearner learner(quick_settings(3000, 0.9), evaluator);
  const FunctionFitting objective({"B1"});
  CompositionalController controller;
  const TaskResult r = learner.learn_task(controller, objective, 0, RecurrentNetwork(), 1);
  EXPECT_TRUE(r.reached_threshold) << "error " << r.error << " after " << r.epochs << " epochs";
  EXPECT_EQ(r.stop_reason, StopReason::target_reached);
  EXPECT_LE(r.error, 0.9);
  EXPECT_LT(r.epochs, 3000u);
  EXPECT_GE(r.evaluations, r.epochs);
  ASSERT_EQ(controller.task_count(), 1u);
  EXPECT_EQ(controller.task_name(0), "B1");
  // The error reported is the controller's loss, exactly, and the outputs are its response.
  EXPECT_EQ(objective.loss(controller, 0, 0), r.error);
  EXPECT_EQ(r.outputs, controller.response(0, objective.inputs(0)));
  EXPECT_EQ(r.gating_weights, Eigen::VectorXd::Ones(1));
  EXPECT_EQ(r.optimizer["name"], testing::learning_optimizer().first);
}

TEST(IncrementalLearner, EarlierTasksAreNotForgotten) {
  SerialEvaluator evaluator;
  IncrementalLearner learner(quick_settings(150, 0.0), evaluator);
  const FunctionFitting objective({"B1", "B2", "B3"});
  CompositionalController controller;
  const RecurrentNetwork prototype;
  std::vector<TaskResult> results;
  std::vector<CompositionalController> snapshots;
  for (std::size_t j = 0; j < 3; ++j) {
    results.push_back(learner.learn_task(controller, objective, j, prototype, IncrementalLearner::task_seed(5, j)));
    snapshots.push_back(controller);
    EXPECT_LT(results.back().error, 50.0) << "task " << j << " trained";  // it did learn something
  }
  ASSERT_EQ(controller.task_count(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(controller.response(k, objective.inputs(k)), results[k].outputs) << "row " << k;
    EXPECT_EQ(objective.loss(controller, k, k), results[k].error);
    EXPECT_EQ(controller.sub_controller(k).parameters(), snapshots[k].sub_controller(k).parameters());
    EXPECT_EQ(controller.gating_coefficients(k), snapshots[k].gating_coefficients(k));
  }
  // Rows 1 and 2 did use the earlier sub-controllers: not a trivial mixture.
  EXPECT_GT(results[2].gating_weights.head(2).sum(), 0.0);
}

TEST(IncrementalLearner, SameSeedSameResultSerialAndOpenMp) {
  const FunctionFitting objective({"B1", "T4"});
  auto learn = [&](Evaluator& evaluator) {
    IncrementalLearner learner(quick_settings(60, 0.0), evaluator);
    CompositionalController controller;
    const std::vector<TaskResult> results = learner.learn_tasks(controller, objective, RecurrentNetwork(), 42);
    nlohmann::json j = nlohmann::json::array();
    for (const auto& r : results) j.push_back(r.to_json(false));
    return std::pair{j, controller.to_json()};
  };
  SerialEvaluator serial;
  OpenMpEvaluator parallel(2);
  const auto a = learn(serial);
  const auto b = learn(parallel);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  ASSERT_EQ(a.first.size(), 2u);
  EXPECT_EQ(a.first[0]["epochs"], 60);
  // A different trial seed gives a different result.
  SerialEvaluator again;
  IncrementalLearner other(quick_settings(60, 0.0), again);
  CompositionalController c;
  EXPECT_NE(other.learn_task(c, objective, 0, RecurrentNetwork(), IncrementalLearner::task_seed(43, 0)).to_json(false),
            a.first[0]);
}

TEST(IncrementalLearner, CallbackSeesEveryGenerationAndCanStop) {
  SerialEvaluator evaluator;
  IncrementalLearner learner(quick_settings(100, 0.0), evaluator);
  std::vector<std::pair<std::size_t, std::uint64_t>> seen;
  learner.on_generation([&](std::size_t row, std::size_t task, const GenerationRecord& rec, const Optimizer&) {
    EXPECT_EQ(row, task);
    seen.emplace_back(row, rec.generation);
    return !(row == 1 && rec.generation == 7);
  });
  const FunctionFitting objective({"B1", "B2", "B3"});
  CompositionalController controller;
  const auto results = learner.learn_tasks(controller, objective, RecurrentNetwork(), 3);
  ASSERT_EQ(results.size(), 2u);  // stopped during the second task
  EXPECT_EQ(results[0].epochs, 100u);
  EXPECT_EQ(results[1].stop_reason, StopReason::callback);
  EXPECT_EQ(results[1].epochs, 7u);
  EXPECT_EQ(controller.task_count(), 2u);  // the stopped task keeps its best so far
  EXPECT_EQ(seen.size(), 107u);
}

// A closed-loop objective (not open loop): the learner must then decode a controller per evaluation.
class ClosedLoopFit final : public ControllerObjective {
 public:
  std::size_t task_count() const override { return 2; }
  std::string task_name(std::size_t task) const override { return task == 0 ? "B1" : "B2"; }
  double loss(const CompositionalController& c, std::size_t row, std::size_t task) const override {
    CompositionalController::StepState state = c.start(row);
    Eigen::VectorXd in(1), out(1);
    double e = 0.0;
    for (int t = 0; t < 100; ++t) {
      in[0] = std::cos(t * 2.0 * 3.141592653589793 / 50.0);
      c.step(state, in, out);
      const double d = out[0] - std::sin((task + 1.0) * t * 2.0 * 3.141592653589793 / 50.0);
      e += d * d;
    }
    return e;
  }
  std::unique_ptr<ControllerObjective> clone() const override { return std::make_unique<ClosedLoopFit>(*this); }
  nlohmann::json describe() const override { return {{"name", "closed-loop-fit"}}; }
};

TEST(IncrementalLearner, WorksWithClosedLoopObjectives) {
  const ClosedLoopFit objective;
  const IncrementalTask task(testing::random_basis(1, 17), objective, 1, RecurrentNetwork(), LearnerSettings{});
  const Genotype x = random_genotype(58, 4, 0.5);
  EXPECT_EQ(task.evaluate(x, {}), objective.loss(task.decode(x), 1, 1));
  SerialEvaluator serial;
  OpenMpEvaluator parallel(2);
  IncrementalLearner a(quick_settings(30, 0.0), serial), b(quick_settings(30, 0.0), parallel);
  CompositionalController ca, cb;
  const auto ra = a.learn_tasks(ca, objective, RecurrentNetwork(), 8);
  const auto rb = b.learn_tasks(cb, objective, RecurrentNetwork(), 8);
  ASSERT_EQ(ra.size(), 2u);
  EXPECT_EQ(ra[1].to_json(false), rb[1].to_json(false));
  EXPECT_EQ(ra[1].outputs.size(), 0);  // no fixed inputs to respond to
  EXPECT_EQ(objective.loss(ca, 1, 1), ra[1].error);
}

TEST(LearnerSettings, JsonRoundTripAndErrorsNameTheField) {
  LearnerSettings s;
  s.optimizer = "random-search";
  s.optimizer_parameters = {{"batch", 3}};
  s.lower = -5.0;
  s.threshold.reset();
  const LearnerSettings back = LearnerSettings::from_json(s.to_json());
  EXPECT_EQ(back.to_json(), s.to_json());
  EXPECT_FALSE(back.threshold.has_value());
  EXPECT_TRUE(std::isinf(LearnerSettings::from_json({}).upper));
  auto field_of = [](const nlohmann::json& j) {
    try {
      LearnerSettings::from_json(j);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field_of({{"init_lower", 1.0}}), "learner.init_lower");
  EXPECT_EQ(field_of({{"lower", 0.0}}), "learner.init_lower");  // the region leaves the bounds
  EXPECT_EQ(field_of({{"gating_init_upper", "wide"}}), "learner.gating_init_upper");
  EXPECT_EQ(field_of({{"max_epochs", -3}}), "learner.max_epochs");
  EXPECT_EQ(field_of({{"max_epochs", 0}, {"threshold", nullptr}}), "learner.max_epochs");
  EXPECT_EQ(field_of({{"epochs", 10}}), "learner.epochs");
  EXPECT_EQ(field_of({{"optimizer", ""}}), "learner.optimizer");

  SerialEvaluator evaluator;
  LearnerSettings unknown;
  unknown.optimizer = "no-such-optimizer";
  IncrementalLearner learner(unknown, evaluator);
  CompositionalController c;
  try {
    learner.learn_task(c, FunctionFitting({"B1"}), 0, RecurrentNetwork(), 1);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "optimizer");
  }
  EXPECT_EQ(c.task_count(), 0u);
  EXPECT_THROW(learner.learn_task(c, FunctionFitting({"B1"}), 1, RecurrentNetwork(), 1), ConfigError);
  EXPECT_THROW(
      learner.learn_task(c, FunctionFitting({"B1"}), 0, RecurrentNetwork({.neurons = 7, .inputs = 2, .outputs = 1}), 1),
      ConfigError);
}

}  // namespace
}  // namespace compctl
