#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/tasks/registry.hpp>
#include <compctl/tasks/snake_episode.hpp>
#include <compctl/tasks/snake_settings_json.hpp>
#include <compctl/tasks/snake_table_task.hpp>
#include <numbers>
#include <thread>
#include <vector>

#include "../angles.hpp"

namespace compctl {
namespace {

using test::kDeg;

SnakeEpisodeResult sinusoid(const SnakeDefinition& d, double offset_degrees, SnakeStyle style,
                            const SnakeEpisodeSettings& settings = {}) {
  const std::vector<double> R(8, 30.0 * kDeg), X(8, offset_degrees * kDeg);
  return run_snake_episode(d, CpgSettings{}, settings, R, X, style);
}

TEST(SnakeEpisode, WheelsPropelHeadFirstIsotropicFrictionBarelyMoves) {
  SnakeDefinition isotropic;
  isotropic.normal_friction = isotropic.tangential_friction;
  const SnakeEpisodeResult wheels = sinusoid(SnakeDefinition{}, 0.0, SnakeStyle::straight);
  const SnakeEpisodeResult slide = sinusoid(isotropic, 0.0, SnakeStyle::straight);
  RecordProperty("anisotropic_d", std::to_string(wheels.distance));
  RecordProperty("isotropic_d", std::to_string(slide.distance));
  EXPECT_EQ(wheels.steps, 120);
  EXPECT_GT(wheels.distance, 4.0);
  EXPECT_GT(wheels.forward, 4.0);  // head first
  EXPECT_LT(slide.distance, 1.5);
  EXPECT_GT(wheels.distance, 3.0 * slide.distance);
  // Straight: R = R_dist log(d + 1) only.
  EXPECT_DOUBLE_EQ(wheels.reward, 10.0 * std::log(wheels.distance + 1.0));
}

TEST(SnakeEpisode, MirroredOffsetsTurnTheOtherWay) {
  const SnakeEpisodeResult left = sinusoid(SnakeDefinition{}, 10.0, SnakeStyle::straight);
  const SnakeEpisodeResult right = sinusoid(SnakeDefinition{}, -10.0, SnakeStyle::straight);
  RecordProperty("left_heading_degrees", std::to_string(left.heading_degrees));
  RecordProperty("right_heading_degrees", std::to_string(right.heading_degrees));
  // Positive offsets bend the body counter-clockwise towards the head: a left turn.
  EXPECT_GT(left.heading_degrees, 90.0);
  EXPECT_LT(right.heading_degrees, -90.0);
  // Not a perfect mirror (the wave itself is not mirrored), but close.
  EXPECT_NEAR(left.heading_degrees, -right.heading_degrees, 0.25 * std::abs(left.heading_degrees));

  // As turning episodes they end at 120 degrees towards the turn, with s on the turn's side.
  const SnakeEpisodeResult l = sinusoid(SnakeDefinition{}, 10.0, SnakeStyle::left);
  const SnakeEpisodeResult r = sinusoid(SnakeDefinition{}, -10.0, SnakeStyle::right);
  EXPECT_TRUE(l.turn_reached);
  EXPECT_TRUE(r.turn_reached);
  EXPECT_LT(l.steps, 120);
  EXPECT_LT(r.steps, 120);
  EXPECT_GE(l.heading_degrees, 120.0);
  EXPECT_LE(r.heading_degrees, -120.0);
  EXPECT_GT(l.side, 0.0);
  EXPECT_LT(r.side, 0.0);
  EXPECT_DOUBLE_EQ(l.reward, 10.0 * std::log(l.distance + 1.0) + 20.0 * l.side);
  EXPECT_DOUBLE_EQ(r.reward, 10.0 * std::log(r.distance + 1.0) - 20.0 * r.side);
  // A gait turning away from the style's side does not end early.
  EXPECT_EQ(sinusoid(SnakeDefinition{}, -10.0, SnakeStyle::left).steps, 120);
}

TEST(SnakeEpisode, TrajectoriesAreInTheInitialFrame) {
  SnakeDefinition d;
  d.initial_x = 3.0;
  d.initial_y = -1.0;
  d.initial_heading = 1.0;
  const SnakeEpisodeResult moved = sinusoid(d, 5.0, SnakeStyle::straight);
  const SnakeEpisodeResult home = sinusoid(SnakeDefinition{}, 5.0, SnakeStyle::straight);
  ASSERT_EQ(moved.centre_of_mass_trajectory.size(), 121u);
  ASSERT_EQ(moved.head_trajectory.size(), 121u);
  EXPECT_EQ(moved.centre_of_mass_trajectory.front(), (Vec2{0.0, 0.0}));
  EXPECT_NEAR(moved.head_trajectory.front().x, 4 * 0.18, 1e-5);
  EXPECT_NEAR(moved.head_trajectory.front().y, 0.0, 1e-5);
  EXPECT_EQ(moved.centre_of_mass_trajectory.back().x, moved.forward);
  EXPECT_EQ(moved.centre_of_mass_trajectory.back().y, moved.side);
  // The same gait elsewhere in the world measures (nearly: Box2D computes in float) the same.
  EXPECT_NEAR(moved.distance, home.distance, 0.01 * home.distance);
  EXPECT_NEAR(moved.side, home.side, 0.01 * home.distance);
  EXPECT_NEAR(moved.heading_degrees, home.heading_degrees, 1.0);
  SnakeEpisodeSettings quiet;
  quiet.record_trajectories = false;
  const SnakeEpisodeResult q = sinusoid(SnakeDefinition{}, 5.0, SnakeStyle::straight, quiet);
  EXPECT_TRUE(q.head_trajectory.empty());
  EXPECT_EQ(q.reward, home.reward);
}

TEST(SnakeEpisode, SameInputsSameResultBitForBitInConcurrentThreads) {
  const std::vector<double> R = {0.2, 0.5, 0.3, 0.6, 0.4, 0.7, 0.3, 0.5};
  const std::vector<double> X = {0.1, -0.05, 0.2, 0.0, -0.1, 0.15, 0.05, -0.2};
  const auto run = [&] {
    return run_snake_episode(SnakeDefinition{}, CpgSettings{}, SnakeEpisodeSettings{}, R, X, SnakeStyle::left);
  };
  const SnakeEpisodeResult serial = run();
  SnakeEpisodeResult a, b;
  std::thread ta([&] { a = run(); });
  std::thread tb([&] { b = run(); });
  ta.join();
  tb.join();
  EXPECT_TRUE(a == serial);
  EXPECT_TRUE(b == serial);
  EXPECT_EQ(a.head_trajectory.size(), static_cast<std::size_t>(serial.steps) + 1);
  // The comparison can fail: another table gives another result.
  std::vector<double> X2 = X;
  X2[4] += 1e-3;
  EXPECT_FALSE(run_snake_episode(SnakeDefinition{}, CpgSettings{}, SnakeEpisodeSettings{}, R, X2, SnakeStyle::left) ==
               serial);
}

TEST(SnakeEpisode, RewardModes) {
  SnakeEpisodeSettings paper;
  EXPECT_DOUBLE_EQ(snake_reward(SnakeStyle::straight, 3.0, -3.0, 0.5, paper), 10.0 * std::log(4.0));
  EXPECT_DOUBLE_EQ(snake_reward(SnakeStyle::left, 3.0, 1.0, 0.5, paper), 10.0 * std::log(4.0) + 10.0);
  EXPECT_DOUBLE_EQ(snake_reward(SnakeStyle::right, 3.0, 1.0, 0.5, paper), 10.0 * std::log(4.0) - 10.0);
  SnakeEpisodeSettings forward;
  forward.reward_mode = SnakeRewardMode::forward;
  EXPECT_DOUBLE_EQ(snake_reward(SnakeStyle::straight, 3.0, 2.0, 2.2, forward), 10.0 * std::log(3.0));
  EXPECT_EQ(snake_reward(SnakeStyle::straight, 3.0, -3.0, 0.0, forward), 0.0);  // backwards earns nothing
  EXPECT_EQ(parse_snake_reward_mode("forward"), SnakeRewardMode::forward);
  EXPECT_EQ(parse_snake_style("right"), SnakeStyle::right);
  EXPECT_THROW(parse_snake_style("up"), ConfigError);
  EXPECT_THROW(parse_snake_reward_mode("sideways"), ConfigError);
  // In an episode, forward mode scores the forward component.
  const SnakeEpisodeResult e = sinusoid(SnakeDefinition{}, 0.0, SnakeStyle::straight, forward);
  EXPECT_DOUBLE_EQ(e.reward, 10.0 * std::log(std::max(e.forward, 0.0) + 1.0));
}

TEST(SnakeEpisode, BadInputsThrow) {
  SnakeEpisodeSettings s;
  s.control_steps = 0;
  try {
    sinusoid(SnakeDefinition{}, 0.0, SnakeStyle::straight, s);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "episode.control_steps");
  }
  s = {};
  s.turn_limit = -1.0;
  EXPECT_THROW(sinusoid(SnakeDefinition{}, 0.0, SnakeStyle::left, s), ConfigError);
  SnakeDefinition d;
  d.servo_gain = std::nan("");
  try {
    sinusoid(d, 0.0, SnakeStyle::straight);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "snake.servo_gain");
  }
  const std::vector<double> seven(7, 0.1), eight(8, 0.1);
  EXPECT_THROW(
      run_snake_episode(SnakeDefinition{}, CpgSettings{}, SnakeEpisodeSettings{}, seven, eight, SnakeStyle::straight),
      std::invalid_argument);
}

TEST(SnakeTableTask, RegisteredForEachStyle) {
  for (const char* style : {"straight", "left", "right"}) {
    const std::string name = std::string("snake-table:") + style;
    auto task = make_task(name, {});
    EXPECT_EQ(task->name(), name);
    EXPECT_EQ(task->dimension(), 16);
    EXPECT_FALSE(task->search_space().has_bounds());
    EXPECT_EQ(task->search_space().init_lower, Eigen::VectorXd::Constant(16, -2.0));
    EXPECT_EQ(task->search_space().init_upper, Eigen::VectorXd::Constant(16, 2.0));
    EXPECT_EQ(task->thread_safety(), ThreadSafety::constant);
    auto again = task_from_description(task->describe());
    EXPECT_EQ(again->describe(), task->describe());
  }
  auto forward = make_task("snake-table:straight", {{"episode", {{"reward_mode", "forward"}}}, {"init_upper", 1.5}});
  EXPECT_EQ(forward->describe()["episode"]["reward_mode"], "forward");
  EXPECT_EQ(task_from_description(forward->describe())->describe(), forward->describe());
  EXPECT_EQ(forward->search_space().init_upper[0], 1.5);
}

TEST(SnakeTableTask, BadSettingsNameTheField) {
  const auto field_of = [](const nlohmann::json& settings) -> std::string {
    try {
      make_task("snake-table:left", settings);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "";
  };
  EXPECT_EQ(field_of({{"snake", {{"segment_mass", -1.0}}}}), "snake.segment_mass");
  EXPECT_EQ(field_of({{"snake", {{"segment_count", 2.5}}}}), "snake.segment_count");
  EXPECT_EQ(field_of({{"snake", {{"wheels", 3}}}}), "snake.wheels");
  EXPECT_EQ(field_of({{"cpg", {{"coupling", "strong"}}}}), "cpg.coupling");
  EXPECT_EQ(field_of({{"episode", {{"reward_mode", "fast"}}}}), "episode.reward_mode");
  EXPECT_EQ(field_of({{"episode", {{"control_steps", 0}}}}), "episode.control_steps");
  EXPECT_EQ(field_of({{"table", {{"offset_max", -0.1}}}}), "table.offset_max");
  EXPECT_EQ(field_of({{"init_lower", 3.0}}), "init_lower");
  EXPECT_EQ(field_of({{"seed", 3}}), "snake-table:left.seed");
}

TEST(SnakeTableTask, FitnessIsMinusTheEpisodeRewardAndEvaluatorsAgree) {
  const SnakeTableTask task(SnakeStyle::right);
  Population population;
  for (int k = 0; k < 4; ++k) {
    Genotype x(16);
    for (int i = 0; i < 16; ++i) x[i] = std::sin(1.7 * i + 0.9 * k) * 2.0;
    population.push_back(x);
  }
  const SnakeEpisodeResult e = task.episode(population[0]);
  EXPECT_EQ(task.evaluate(population[0], {}), -e.reward);
  EXPECT_EQ(task.table(population[0]), decode_cpg_table(population[0]));
  SerialEvaluator serial;
  OpenMpEvaluator parallel(2);
  const std::vector<double> a = serial.evaluate(task, population, 1, 0);
  const std::vector<double> b = parallel.evaluate(task, population, 1, 0);
  EXPECT_EQ(a, b);
  EXPECT_NE(a[0], a[1]);
  EXPECT_THROW(task.evaluate(Genotype::Zero(15), {}), std::invalid_argument);
}

TEST(SnakeSettingsJson, RoundTrips) {
  SnakeDefinition d;
  d.segment_count = 7;
  d.normal_friction = 0.8;
  const SnakeDefinition back = snake_definition_from_json(to_json(d));
  EXPECT_EQ(back.segment_count, 7);
  EXPECT_EQ(back.normal_friction, 0.8);
  EXPECT_EQ(to_json(back), to_json(d));
  CpgSettings c;
  c.coupling = 12.5;
  EXPECT_EQ(to_json(cpg_settings_from_json(to_json(c))), to_json(c));
  SnakeEpisodeSettings s;
  s.reward_mode = SnakeRewardMode::forward;
  s.control_steps = 80;
  EXPECT_EQ(to_json(snake_episode_settings_from_json(to_json(s))), to_json(s));
  CpgTableRange r{0.5, 0.25};
  EXPECT_EQ(to_json(cpg_table_range_from_json(to_json(r))), to_json(r));
  EXPECT_EQ(snake_definition_from_json(nlohmann::json::object()).segment_count, 9);
  EXPECT_THROW(snake_definition_from_json(nlohmann::json::array()), ConfigError);
}

}  // namespace
}  // namespace compctl
