// Tests of the steered snake runs (tasks/experiments/snake_schedule.hpp): schedules, blending, the goal rule.
#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/tasks/controllers/table_sub_controller.hpp>
#include <compctl/tasks/experiments/snake_schedule.hpp>
#include <numbers>

#include "../../angles.hpp"

namespace compctl {
namespace {

using test::kDeg;

SnakeLocomotionSettings settings_with(int steps) {
  SnakeLocomotionSettings s;
  s.episode.control_steps = steps;
  return s;
}

// Genes: amplitudes at logistic(0.5) R_max for every joint, all offsets tanh(offset_gene) X_max. Positive
// offsets bend the body to the left, which turns the snake left (snake_definition.hpp).
std::unique_ptr<SubController> gait(const SnakeLocomotionSettings& s, double offset_gene) {
  auto sub = std::make_unique<TableSubController>(s.prototype());
  Eigen::VectorXd genes(16);
  genes.head(8).setConstant(0.5);
  genes.tail(8).setConstant(offset_gene);
  sub->set_parameters(genes);
  return sub;
}

// A hand-built three-style controller: rows straight, left, right, each with (almost) all weight on its own
// sub-controller, and a little on the others so that the mixing is exercised.
CompositionalController hand_built(const SnakeLocomotionSettings& s) {
  CompositionalController c(4.0);
  c.add_task(gait(s, 0.0), Eigen::VectorXd::Constant(1, 0.0), "straight");
  c.add_task(gait(s, 0.8), Eigen::Vector2d(-0.3, 0.4), "left");
  c.add_task(gait(s, -0.8), Eigen::Vector3d(-0.3, -0.4, 0.5), "right");
  return c;
}

TEST(SnakeSchedule, ParsesAndNamesBadEntries) {
  const auto e = parse_snake_schedule("straight:2,left:3.5,right:0.25");
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[1], (SnakeScheduleEntry{SnakeStyle::left, 3.5}));
  EXPECT_EQ(e[2].duration, 0.25);
  for (const char* bad : {"", "straight", "up:2", "left:", "left:0", "left:-1", "left:2s", "left:nan", "left:2,,"}) {
    try {
      parse_snake_schedule(bad, "--schedule");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const ConfigError& err) {
      EXPECT_EQ(err.field(), "--schedule") << bad;
    }
  }
}

TEST(SnakeSchedule, OneStyleReproducesTheEpisodeBitForBit) {
  const SnakeLocomotionSettings s = settings_with(40);
  const SnakeLocomotion objective(s);
  const CompositionalController c = hand_built(s);
  for (std::size_t row = 0; row < 3; ++row) {
    const SnakeStyle style = objective.style(row);
    const SnakeEpisodeResult episode = objective.episode(c, row, style);
    // Two seconds = 40 control steps; a turning episode may have ended earlier at the turn limit.
    const SnakeSteeredRun run = run_snake_schedule(objective, c, {{style, 2.0}});
    ASSERT_EQ(run.steps, 40);
    ASSERT_EQ(run.records.size(), 41u);
    EXPECT_TRUE(run.switches.empty());
    ASSERT_LE(episode.head_trajectory.size(), run.records.size());
    for (std::size_t i = 0; i < episode.head_trajectory.size(); ++i) {
      EXPECT_EQ(run.records[i].head, episode.head_trajectory[i]) << to_string(style) << " step " << i;
      EXPECT_EQ(run.records[i].centre_of_mass, episode.centre_of_mass_trajectory[i]) << i;
      EXPECT_EQ(run.records[i].table, objective.mixed_table(c, row));
      EXPECT_EQ(run.records[i].segments.size(), 9u);
    }
    // The same stop rule as the episode: the same length and the same end.
    const SnakeSteeredRun same = run_snake_style(objective, c, style, 40, true);
    EXPECT_EQ(same.steps, episode.steps) << to_string(style);
    const Vec2 end = same.records.back().centre_of_mass;
    EXPECT_EQ(end.x, episode.forward);
    EXPECT_EQ(end.y, episode.side);
    EXPECT_EQ(same.records.back().heading * (180.0 / std::numbers::pi), episode.heading_degrees);
  }
}

TEST(SnakeSchedule, SwitchChangesTheRowAtTheRightStepAndKeepsTheCpgState) {
  const SnakeLocomotionSettings s = settings_with(40);
  const SnakeLocomotion objective(s);
  const CompositionalController c = hand_built(s);
  const SnakeSteeredRun run = run_snake_schedule(objective, c, {{SnakeStyle::straight, 1.0}, {SnakeStyle::left, 1.5}});
  ASSERT_EQ(run.steps, 50);
  ASSERT_EQ(run.switches.size(), 1u);
  EXPECT_EQ(run.switches[0].step, 21);
  EXPECT_DOUBLE_EQ(run.switches[0].time, 1.0);
  EXPECT_EQ(run.switches[0].from, SnakeStyle::straight);
  EXPECT_EQ(run.switches[0].to, SnakeStyle::left);
  const Eigen::VectorXd straight = c.gating_weights(0), left = c.gating_weights(1);
  for (int i = 1; i <= 20; ++i) EXPECT_EQ(run.records[i].weights, straight) << i;
  for (int i = 21; i <= 50; ++i) {
    EXPECT_EQ(run.records[i].weights, left) << i;
    EXPECT_EQ(run.records[i].table, objective.mixed_table(c, 1)) << i;
  }
  // Up to the switch it is the straight run.
  const SnakeSteeredRun straight_only = run_snake_style(objective, c, SnakeStyle::straight, 20, false);
  for (int i = 0; i <= 20; ++i) EXPECT_EQ(run.records[i].head, straight_only.records[i].head) << i;
  // And it turns left after the switch.
  EXPECT_GT(run.records[50].heading - run.records[20].heading, 10.0 * kDeg);
}

TEST(SnakeSchedule, BlendMovesTheRowContinuously) {
  const SnakeLocomotionSettings s = settings_with(40);
  const SnakeLocomotion objective(s);
  const CompositionalController c = hand_built(s);
  const double blend = 0.5;  // 10 control steps
  const SnakeSteeredRun run = run_snake_schedule(
      objective, c, {{SnakeStyle::straight, 1.0}, {SnakeStyle::left, 0.3}, {SnakeStyle::right, 1.2}}, blend);
  ASSERT_EQ(run.switches.size(), 2u);
  const int blend_steps = 10;
  double largest = 0.0;
  for (std::size_t i = 1; i + 1 < run.records.size(); ++i) {
    const double change = (run.records[i + 1].weights - run.records[i].weights).cwiseAbs().maxCoeff();
    largest = std::max(largest, change);
    EXPECT_LE(change, 1.0 / blend_steps + 1e-12) << "step " << i;
    EXPECT_NEAR(run.records[i].weights.sum(), 1.0, 1e-12);
  }
  EXPECT_GT(largest, 0.5 / blend_steps);  // it did move
  // The second switch comes in mid-blend (0.3 s < 0.5 s): the row goes from the blended one, not from left's.
  const SnakeSteeringRecord& before = run.records[static_cast<std::size_t>(run.switches[1].step - 1)];
  EXPECT_LT(before.blend, 1.0);
  // Once blended in, the row is exactly the target's, and the blend without a switch never starts.
  EXPECT_EQ(run.records.back().weights, c.gating_weights(2));
  EXPECT_EQ(run.records.back().table, objective.mixed_table(c, 2));
  EXPECT_EQ(run.records[20].weights, c.gating_weights(0));
  EXPECT_THROW(run_snake_schedule(objective, c, {{SnakeStyle::left, 1.0}}, -1.0), ConfigError);
}

TEST(SnakeGoal, RuleTurnsTowardsTheGoalWithHysteresis) {
  const SnakeGoalRule rule;  // on 20 degrees, off 5
  EXPECT_EQ(rule.decide(SnakeStyle::straight, 30 * kDeg), SnakeStyle::left);
  EXPECT_EQ(rule.decide(SnakeStyle::straight, -30 * kDeg), SnakeStyle::right);
  EXPECT_EQ(rule.decide(SnakeStyle::straight, 10 * kDeg), SnakeStyle::straight);
  EXPECT_EQ(rule.decide(SnakeStyle::left, 10 * kDeg), SnakeStyle::left);  // hysteresis: keeps turning
  EXPECT_EQ(rule.decide(SnakeStyle::left, 3 * kDeg), SnakeStyle::straight);
  EXPECT_EQ(rule.decide(SnakeStyle::right, -10 * kDeg), SnakeStyle::right);
  EXPECT_EQ(rule.decide(SnakeStyle::right, -3 * kDeg), SnakeStyle::straight);
  EXPECT_EQ(rule.decide(SnakeStyle::left, -30 * kDeg), SnakeStyle::right);
  // Bearing: snake pointing along +x (head ahead of the centre of mass), goal to the left.
  EXPECT_NEAR(snake_goal_bearing({0.5, 0.0}, {0.0, 0.0}, {0.5, 2.0}), std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(snake_goal_bearing({0.5, 0.0}, {0.0, 0.0}, {3.0, -2.5}), -std::numbers::pi / 4, 1e-12);
  EXPECT_NEAR(std::abs(snake_goal_bearing({0.5, 0.0}, {0.0, 0.0}, {-3.0, 0.0})), std::numbers::pi, 1e-12);
  SnakeGoalRule bad;
  bad.turn_off = bad.turn_on;
  EXPECT_THROW(bad.validate(), ConfigError);
}

TEST(SnakeGoal, TurnsLeftFirstTowardsAGoalOnTheLeft) {
  const SnakeLocomotionSettings s = settings_with(40);
  const SnakeLocomotion objective(s);
  const CompositionalController c = hand_built(s);
  SnakeGoal goal;
  goal.position = {0.5, 2.0};
  goal.time_limit = 8.0;
  const SnakeSteeredRun run = run_snake_goal(objective, c, goal, 0.25);
  // The rule's first choice, from the start (straight before it), is left: the goal is well to the left.
  ASSERT_GT(run.records.size(), 1u);
  EXPECT_EQ(run.records[0].style, SnakeStyle::left);
  EXPECT_EQ(run.records[1].style, SnakeStyle::left);
  ASSERT_TRUE(run.goal.has_value());
  // It heads left and gets closer than it started.
  const double start = std::hypot(goal.position.x - run.records[0].head.x, goal.position.y - run.records[0].head.y);
  EXPECT_LT(run.final_goal_distance, start);
  EXPECT_GT(run.records.back().heading, 30.0 * kDeg);
  EXPECT_EQ(run.records.size(), static_cast<std::size_t>(run.steps) + 1);
  EXPECT_EQ(run.arrived, run.final_goal_distance <= goal.radius);
}

TEST(SnakeGoal, EscapesStraightAfterTurningTooFarWithoutFacingTheGoal) {
  const SnakeLocomotionSettings s = settings_with(40);
  const SnakeLocomotion objective(s);
  const CompositionalController c = hand_built(s);
  SnakeGoal goal;
  goal.position = {-3.0, 0.5};  // behind and a little to the left: far more than max_turn away
  goal.time_limit = 6.0;
  goal.rule.max_turn = 15.0 * kDeg;
  goal.rule.escape_steps = 10;
  const SnakeSteeredRun run = run_snake_goal(objective, c, goal);
  EXPECT_EQ(run.records[1].style, SnakeStyle::left);
  std::size_t escape = 0;
  for (const SnakeSwitch& w : run.switches)
    if (w.to == SnakeStyle::straight && escape == 0) escape = static_cast<std::size_t>(w.step);
  ASSERT_GT(escape, 0u) << "never escaped";
  // It escaped because it had turned more than max_turn (the goal was still well off to the side) ...
  EXPECT_GT(std::abs(run.records[escape - 1].heading - run.records[0].heading), goal.rule.max_turn);
  const SnakeSteeringRecord& at = run.records[escape - 1];
  EXPECT_GT(std::abs(snake_goal_bearing(at.head, at.centre_of_mass, goal.position)), goal.rule.turn_off);
  // ... and held straight for escape_steps control steps.
  ASSERT_GE(run.records.size(), escape + 10);
  for (std::size_t i = escape; i < escape + 10; ++i) EXPECT_EQ(run.records[i].style, SnakeStyle::straight) << i;
}

}  // namespace
}  // namespace compctl
