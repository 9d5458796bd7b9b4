#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>
#include <compctl/tasks/experiments/snake_controller_file.hpp>
#include <compctl/tasks/experiments/snake_experiment.hpp>
#include <compctl/tasks/experiments/snake_training.hpp>
#include <compctl/tasks/registry.hpp>
#include <compctl/tasks/snake_locomotion.hpp>
#include <compctl/tasks/snake_locomotion_settings.hpp>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace compctl {
namespace {

// Short episodes keep these tests fast; the physics is the same at any length.
SnakeLocomotionSettings short_settings(int steps = 30) {
  SnakeLocomotionSettings s;
  s.episode.control_steps = steps;
  return s;
}

Eigen::VectorXd random_genes(std::uint64_t seed, Eigen::Index n = 16) {
  Rng rng(seed);
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = rng.uniform(-2.0, 2.0);
  return x;
}

std::unique_ptr<SubController> table_with(const SnakeLocomotionSettings& s, const Eigen::VectorXd& genes) {
  auto sub = std::make_unique<TableSubController>(s.prototype());
  sub->set_parameters(genes);
  return sub;
}

// The sub-controller's own decoded table, split into amplitudes and offsets.
CpgTable decoded(const SnakeLocomotionSettings& s, const Eigen::VectorXd& genes) {
  const Eigen::VectorXd v = table_with(s, genes)->response(Eigen::MatrixXd(0, 1)).col(0);
  const std::size_t n = static_cast<std::size_t>(v.size() / 2);
  CpgTable t;
  t.amplitudes.assign(v.data(), v.data() + n);
  t.offsets.assign(v.data() + n, v.data() + 2 * n);
  return t;
}

std::string field_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "(no error)";
}

// Row 2's training (objective task 2) over two frozen rows of random tables, straight and left: what the learner's
// fast path and a worker rank's rebuild are tested on.
std::unique_ptr<IncrementalTask> right_over_two_frozen_rows(const SnakeLocomotionSettings& s,
                                                            const SnakeLocomotion& objective) {
  CompositionalController frozen(4.0);
  frozen.add_task(table_with(s, random_genes(11)), Eigen::VectorXd::Constant(1, 0.0), "straight");
  frozen.add_task(table_with(s, random_genes(12)), random_genes(13, 2), "left");
  return std::make_unique<IncrementalTask>(frozen, objective, 2, s.prototype(), SnakeExperiment::default_learner());
}

TEST(SnakeLocomotion, OneSubControllerIsRunSnakeEpisodeOnItsDecodedTableBitForBit) {
  const SnakeLocomotionSettings s = short_settings();
  const SnakeLocomotion objective(s);
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Eigen::VectorXd genes = random_genes(seed);
    CompositionalController c(4.0);
    c.add_task(table_with(s, genes), Eigen::VectorXd::Constant(1, 0.37), "straight");
    const CpgTable table = decoded(s, genes);
    EXPECT_EQ(objective.mixed_table(c, 0), table);
    for (std::size_t task = 0; task < 3; ++task) {
      SnakeEpisodeSettings quiet = s.episode;
      quiet.record_trajectories = false;
      const SnakeEpisodeResult direct = run_snake_episode(s.snake, s.cpg, quiet, table, objective.style(task));
      EXPECT_EQ(objective.loss(c, 0, task), -direct.reward) << "seed " << seed << " task " << task;
      // The report path too, trajectories and all.
      const SnakeEpisodeResult full = run_snake_episode(s.snake, s.cpg, s.episode, table, objective.style(task));
      EXPECT_EQ(objective.episode(c, 0, objective.style(task)), full);
      EXPECT_EQ(full.reward, direct.reward);
    }
    // The table is decode_cpg_table's: offsets exactly, amplitudes up to the last bit (R / (1 + e) against
    // R * (1 / (1 + e)); see the header).
    const CpgTable reference = decode_cpg_table(genes, s.table);
    EXPECT_EQ(table.offsets, reference.offsets);
    for (std::size_t i = 0; i < table.amplitudes.size(); ++i)
      EXPECT_NEAR(table.amplitudes[i], reference.amplitudes[i], 4e-16 * reference.amplitudes[i]);
  }
}

TEST(SnakeLocomotion, LearnerFastPathMatchesTheDecodedControllerBitForBit) {
  const SnakeLocomotionSettings s = short_settings(20);
  const SnakeLocomotion objective(s);
  const std::unique_ptr<IncrementalTask> trained = right_over_two_frozen_rows(s, objective);
  const IncrementalTask& task = *trained;
  for (std::uint64_t seed : {21u, 22u}) {
    const Genotype x = random_genes(seed, 19);
    EXPECT_EQ(task.evaluate(x, EvalContext{}), task.evaluate_by_decoding(x));
  }
}

// What `compctl snake --evaluator mpi` relies on: a worker rank rebuilds a row's training from its description, frozen
// rows included, and evaluates with the same bits; another objective is refused by name.
TEST(SnakeLocomotion, IncrementalTaskIsRebuiltFromItsDescriptionBitForBit) {
  const SnakeLocomotionSettings s = short_settings(20);
  const SnakeLocomotion objective(s);
  const std::unique_ptr<IncrementalTask> trained = right_over_two_frozen_rows(s, objective);
  const IncrementalTask& task = *trained;
  const std::unique_ptr<Task> again = task_from_description(task.describe());
  EXPECT_EQ(again->describe(), task.describe());
  for (std::uint64_t seed : {21u, 22u}) {
    const Genotype x = random_genes(seed, 19);
    EXPECT_EQ(again->evaluate(x, EvalContext{}), task.evaluate(x, EvalContext{}));
  }
  nlohmann::json other = task.describe();
  other["objective"]["name"] = "function-fitting";
  EXPECT_EQ(field_of([&] { task_from_description(other); }), "task.objective.name");
}

// A malformed description (a rank's message gone wrong, a hand-made one) is a ConfigError naming the member and its
// value, not a JSON library's exception.
TEST(SnakeLocomotion, MalformedIncrementalDescriptionNamesTheMemberAndValue) {
  const SnakeLocomotionSettings s = short_settings(20);
  const SnakeLocomotion objective(s);
  const nlohmann::json good = right_over_two_frozen_rows(s, objective)->describe();
  struct Case {
    std::function<void(nlohmann::json&)> spoil;
    std::string field, value;
  };
  const std::vector<Case> cases = {
      {[](nlohmann::json& d) { d.erase("objective"); }, "task.objective", "(missing)"},
      {[](nlohmann::json& d) { d["objective"] = "snake"; }, "task.objective", "\"snake\""},
      {[](nlohmann::json& d) { d["objective"]["episode"]["control_steps"] = "many"; },
       "task.objective.episode.control_steps", "\"many\""},
      {[](nlohmann::json& d) { d["task"] = "two"; }, "task.task", "\"two\""},
      {[](nlohmann::json& d) { d["task"] = 7; }, "task.task", "7"},
      {[](nlohmann::json& d) { d["frozen"] = 5; }, "task.frozen", "5"},
      {[](nlohmann::json& d) { d["frozen"]["tasks"][1].erase("gating_coefficients"); }, "task.frozen", ""},
      {[](nlohmann::json& d) { d["learner"] = nlohmann::json::array(); }, "task.learner", "[]"},
      {[](nlohmann::json& d) { d["learner"]["max_evaluations"] = "lots"; }, "task.learner.max_evaluations", "\"lots\""},
  };
  for (const auto& c : cases) {
    nlohmann::json d = good;
    c.spoil(d);
    try {
      task_from_description(d);
      ADD_FAILURE() << d.dump() << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), c.field) << e.what();
      if (!c.value.empty()) {
        EXPECT_EQ(e.value(), c.value) << e.what();
      }
      EXPECT_NE(std::string(e.what()).find("'" + c.field + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(SnakeLocomotion, AllGatingWeightOnOneSubControllerGivesExactlyItsEpisode) {
  const SnakeLocomotionSettings s = short_settings();
  const SnakeLocomotion objective(s);
  const Eigen::VectorXd genes[3] = {random_genes(5), random_genes(6), random_genes(7)};
  for (int chosen = 0; chosen < 3; ++chosen) {
    CompositionalController c(4.0);
    c.add_task(table_with(s, genes[0]), Eigen::VectorXd::Constant(1, 0.0), "straight");
    c.add_task(table_with(s, genes[1]), Eigen::Vector2d(0.1, -0.2), "left");
    // exp(tau (g - max)) underflows to exactly 0 for g = -1000: row 2 is exactly sub-controller `chosen`.
    Eigen::VectorXd g = Eigen::VectorXd::Constant(3, -1000.0);
    g[chosen] = 0.0;
    c.add_task(table_with(s, genes[2]), g, "right");
    ASSERT_EQ(c.gating_weights(2)[chosen], 1.0);

    CompositionalController alone(4.0);
    alone.add_task(table_with(s, genes[chosen]), Eigen::VectorXd::Constant(1, 0.0), "only");
    EXPECT_EQ(objective.mixed_table(c, 2), objective.mixed_table(alone, 0));
    EXPECT_EQ(objective.mixed_table(c, 2), decoded(s, genes[chosen]));
    for (SnakeStyle style : {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right})
      EXPECT_EQ(objective.episode(c, 2, style),
                run_snake_episode(s.snake, s.cpg, s.episode, decoded(s, genes[chosen]), style));
    EXPECT_EQ(objective.loss(c, 2, 1), objective.loss(alone, 0, 1));
  }
}

TEST(SnakeLocomotion, MixedTableIsTheWeightedSumOfTheDecodedTables) {
  const SnakeLocomotionSettings s = short_settings();
  const SnakeLocomotion objective(s);
  CompositionalController c(4.0);
  c.add_task(table_with(s, random_genes(1)), Eigen::VectorXd::Constant(1, 0.0), "straight");
  c.add_task(table_with(s, random_genes(2)), Eigen::Vector2d(0.3, -0.4), "left");
  const Eigen::VectorXd w = c.gating_weights(1);
  const CpgTable a = decoded(s, random_genes(1)), b = decoded(s, random_genes(2));
  const CpgTable mixed = objective.mixed_table(c, 1);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_NEAR(mixed.amplitudes[i], w[0] * a.amplitudes[i] + w[1] * b.amplitudes[i], 1e-15);
    EXPECT_NEAR(mixed.offsets[i], w[0] * a.offsets[i] + w[1] * b.offsets[i], 1e-15);
    EXPECT_GE(mixed.amplitudes[i], 0.0);
  }
  // Row 0 does not see sub-controller 1 at all.
  EXPECT_EQ(objective.mixed_table(c, 0), a);
}

TEST(SnakeLocomotion, BadTablesAndControllers) {
  const SnakeLocomotion objective(short_settings(5));
  Eigen::MatrixXd table = Eigen::MatrixXd::Constant(16, 1, 0.2);
  EXPECT_TRUE(std::isfinite(objective.output_loss(0, table)));
  table(3, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(objective.output_loss(0, table)));
  table(3, 0) = -0.1;  // a negative amplitude (offsets may be negative)
  EXPECT_TRUE(std::isnan(objective.output_loss(0, table)));
  table(3, 0) = 0.2;
  table(12, 0) = -0.1;
  EXPECT_TRUE(std::isfinite(objective.output_loss(0, table)));
  EXPECT_EQ(field_of([&] { objective.output_loss(0, Eigen::MatrixXd::Zero(15, 1)); }), "outputs");
  EXPECT_EQ(field_of([&] { objective.output_loss(3, table); }), "task");

  // A function-fitting controller (one input, one output) is not a snake controller.
  CompositionalController fitting(4.0);
  fitting.add_task(std::make_unique<RecurrentNetwork>(), Eigen::VectorXd::Zero(1), "B1");
  try {
    objective.check_controller(fitting);
    ADD_FAILURE() << "no error";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("tasks[0].sub_controller"), std::string::npos) << e.what();
  }
  EXPECT_THROW(objective.episode(fitting, 0, SnakeStyle::left), StateError);
  CompositionalController empty(4.0);
  EXPECT_EQ(field_of([&] { objective.mixed_table(empty, 0); }), "row");
}

TEST(SnakeLocomotionSettings, JsonRoundTripAndBadFieldsNamed) {
  SnakeLocomotionSettings s;
  s.episode.control_steps = 77;
  s.episode.reward_mode = SnakeRewardMode::forward;
  s.table.amplitude_max = 0.5;
  s.styles = {SnakeStyle::right, SnakeStyle::left};
  const SnakeLocomotionSettings back = SnakeLocomotionSettings::from_json(s.to_json());
  EXPECT_EQ(back.to_json(), s.to_json());
  EXPECT_EQ(back.episode.control_steps, 77);
  EXPECT_EQ(back.styles, s.styles);
  EXPECT_EQ(back.prototype().settings(), s.prototype().settings());

  using J = nlohmann::json;
  auto bad = [](const J& j) { return field_of([&] { SnakeLocomotionSettings::from_json(j); }); };
  EXPECT_EQ(bad({{"snake", {{"segment_mass", -1.0}}}}), "snake.segment_mass");
  EXPECT_EQ(bad({{"episode", {{"control_steps", 0}}}}), "episode.control_steps");
  EXPECT_EQ(bad({{"episode", {{"reward_mode", "sideways"}}}}), "episode.reward_mode");
  EXPECT_EQ(bad({{"table", {{"amplitude_max", 0.0}}}}), "table.amplitude_max");
  EXPECT_EQ(bad({{"styles", J::array({"left", "up"})}}), "styles[1]");
  EXPECT_EQ(bad({{"styles", J::array({"left", "left"})}}), "styles");
  EXPECT_EQ(bad({{"styles", J::array()}}), "styles");
  EXPECT_EQ(bad({{"speed", 3}}), "speed");
  EXPECT_EQ(field_of([] { parse_snake_styles({"straight", "north"}, "--styles"); }), "--styles");
}

TEST(SnakeExperiment, DefaultsAreThePapersAndJsonRoundTrips) {
  const SnakeExperiment e;
  EXPECT_EQ(e.learner.optimizer, "rbm-es");
  EXPECT_EQ(e.learner.max_evaluations, 600u);
  EXPECT_EQ(e.learner.max_epochs, 0u);
  EXPECT_FALSE(e.learner.threshold.has_value());
  EXPECT_EQ(e.learner.init_lower, -2.0);
  EXPECT_EQ(e.learner.init_upper, 2.0);
  EXPECT_EQ(e.learner.gating_init_lower, LearnerSettings{}.gating_init_lower);
  EXPECT_EQ(e.learner.gating_init_upper, LearnerSettings{}.gating_init_upper);
  EXPECT_EQ(e.locomotion.styles.size(), 3u);
  EXPECT_EQ(SnakeExperiment::from_json(e.to_json()).to_json(), e.to_json());

  // Learner overrides lie over the snake's defaults, not the learner's.
  const SnakeExperiment o = SnakeExperiment::from_json({{"learner", {{"max_evaluations", 90}}}, {"tau", 2.0}});
  EXPECT_EQ(o.learner.max_evaluations, 90u);
  EXPECT_EQ(o.learner.optimizer, "rbm-es");
  EXPECT_EQ(o.learner.init_lower, -2.0);
  EXPECT_EQ(o.tau, 2.0);

  using J = nlohmann::json;
  auto bad = [](const J& j) { return field_of([&] { SnakeExperiment::from_json(j); }); };
  EXPECT_EQ(bad({{"learner", {{"max_evaluations", -1}}}}), "learner.max_evaluations");
  EXPECT_EQ(bad({{"learner", {{"max_evaluations", 0}}}}), "learner.max_epochs");  // no limit left at all
  EXPECT_EQ(bad({{"learner", {{"speed", 1}}}}), "learner.speed");
  EXPECT_EQ(bad({{"tau", -1.0}}), "tau");
  EXPECT_EQ(bad({{"episode", {{"turn_limit", -1.0}}}}), "episode.turn_limit");
  EXPECT_EQ(bad({{"styles", J::array({"spiral"})}}), "styles[0]");
  EXPECT_EQ(bad({{"learners", J::object()}}), "learners");
}

TEST(LearnerSettings, MaxEvaluationsIsAnEpisodeBudget) {
  LearnerSettings s = SnakeExperiment::default_learner();
  s.max_evaluations = 20;
  const LearnerSettings back = LearnerSettings::from_json(s.to_json());
  EXPECT_EQ(back.max_evaluations, 20u);
  EXPECT_EQ(LearnerSettings{}.max_evaluations, 0u);  // none by default: the fitting experiment is unchanged
  EXPECT_EQ(LearnerSettings::from_json(nlohmann::json::object()).max_evaluations, 0u);

  // rbm-es draws 9 per generation: 20 episodes are 3 generations (the budget is checked before each one).
  SerialEvaluator serial;
  SnakeExperiment e;
  e.locomotion = short_settings(10);
  e.locomotion.styles = {SnakeStyle::left};
  e.learner.max_evaluations = 20;
  const SnakeTrainingResult r = train_snake(e, serial, 4);
  ASSERT_EQ(r.styles.size(), 1u);
  EXPECT_EQ(r.styles[0].training.evaluations, 27u);
  EXPECT_EQ(r.styles[0].training.epochs, 3u);
  EXPECT_EQ(r.styles[0].training.stop_reason, StopReason::max_evaluations);
}

TEST(TrainSnake, ShortTrainingKeepsEveryStyleAndIsThreadCountIndependent) {
  SnakeExperiment e;
  e.locomotion = short_settings(20);
  e.learner.max_evaluations = 18;
  SerialEvaluator serial;
  OpenMpEvaluator two(2);
  const SnakeTrainingResult a = train_snake(e, serial, 9);
  const SnakeTrainingResult b = train_snake(e, two, 9);
  EXPECT_EQ(a.to_json(false).dump(), b.to_json(false).dump());

  ASSERT_EQ(a.styles.size(), 3u);
  const SnakeLocomotion objective(e.locomotion);
  for (std::size_t k = 0; k < 3; ++k) {
    const SnakeStyleResult& s = a.styles[k];
    EXPECT_EQ(s.style, e.locomotion.styles[k]);
    EXPECT_EQ(s.training.row, k);
    EXPECT_EQ(s.training.evaluations, 18u);
    // The kept controller's replay is the training's best, bit for bit, with its sign.
    EXPECT_EQ(s.episode.reward, -s.training.error);
    // Re-evaluated after the later styles were trained: nothing forgotten, by construction.
    EXPECT_EQ(s.reward_after_all, s.episode.reward);
    EXPECT_EQ(objective.episode(a.controller, k, s.style), s.episode);
    EXPECT_EQ(s.episode.head_trajectory.size(), static_cast<std::size_t>(s.episode.steps) + 1);
    EXPECT_EQ(s.training.gating_weights.size(), static_cast<Eigen::Index>(k + 1));
    EXPECT_NEAR(s.training.gating_weights.sum(), 1.0, 1e-12);
    EXPECT_EQ(a.controller.task_name(k), to_string(s.style));
  }
  // The saved controller loads back and plays the same episodes.
  const CompositionalController loaded =
      CompositionalController::from_json(snake_controller_json(a.controller, e.locomotion));
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_EQ(objective.episode(loaded, k, a.styles[k].style).reward, a.styles[k].episode.reward);
}

}  // namespace
}  // namespace compctl
