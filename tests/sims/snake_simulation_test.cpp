#include <compctl/core/error.hpp>
#include <compctl/sims/snake_definition.hpp>
#include <compctl/sims/snake_simulation.hpp>
#include <compctl/sims/vec2.hpp>
#include <compctl/sims/wheel_friction.hpp>

// By construction no sims header includes Box2D (sims/CMakeLists.txt also refuses to configure if one
// does); this checks it for the headers included above.
#if defined(BOX2D_H) || defined(B2_MATH_H)
#error "a compctl/sims header includes Box2D"
#endif

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <thread>
#include <vector>

#include "../angles.hpp"

namespace compctl {
namespace {

using test::kDeg;

// A head-to-tail travelling wave x_i = offset + amplitude sin(2 pi t - i 2 pi / N) without the CPG, set at
// every substep, as the episode does.
void drive_wave(SnakeSimulation& sim, int control_steps, double amplitude, double offset,
                const std::function<void(const SnakeSimulation&)>& after_step = {}) {
  const int joints = sim.joint_count();
  const double lag = 2.0 * std::numbers::pi / sim.segment_count();
  std::vector<double> targets(static_cast<std::size_t>(joints));
  for (int step = 0; step < control_steps; ++step) {
    for (int k = 0; k < sim.definition().substeps; ++k) {
      const double t = sim.time() + sim.definition().substep_duration();
      for (int i = 0; i < joints; ++i)
        targets[static_cast<std::size_t>(i)] = offset + amplitude * std::sin(2.0 * std::numbers::pi * t - i * lag);
      sim.set_joint_targets(targets);
      sim.substep();
    }
    if (after_step) after_step(sim);
  }
}

double distance_from(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

TEST(SnakeDefinition, DefaultsAreTheDesignPages) {
  const SnakeDefinition d;
  EXPECT_NO_THROW(d.validate());
  EXPECT_EQ(d.segment_count, 9);
  EXPECT_EQ(d.joint_count(), 8);
  EXPECT_DOUBLE_EQ(d.substep_duration(), 0.005);
  EXPECT_DOUBLE_EQ(d.joint_limit, 60.0 * kDeg);
  EXPECT_GT(d.normal_friction, 5.0 * d.tangential_friction);
}

TEST(SnakeDefinition, InvalidFieldsAreNamed) {
  const auto expect_field = [](const std::function<void(SnakeDefinition&)>& spoil, const std::string& field) {
    SnakeDefinition d;
    spoil(d);
    try {
      SnakeSimulation sim(d);
      ADD_FAILURE() << "no SnakeDefinitionError for " << field;
    } catch (const SnakeDefinitionError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  expect_field([](SnakeDefinition& d) { d.segment_count = 1; }, "snake.segment_count");
  expect_field([](SnakeDefinition& d) { d.segment_length = 0.0; }, "snake.segment_length");
  expect_field([](SnakeDefinition& d) { d.segment_width = -0.1; }, "snake.segment_width");
  expect_field([](SnakeDefinition& d) { d.segment_mass = std::nan(""); }, "snake.segment_mass");
  expect_field([](SnakeDefinition& d) { d.joint_limit = 4.0; }, "snake.joint_limit");
  expect_field([](SnakeDefinition& d) { d.servo_gain = -1.0; }, "snake.servo_gain");
  expect_field([](SnakeDefinition& d) { d.max_motor_torque = INFINITY; }, "snake.max_motor_torque");
  expect_field([](SnakeDefinition& d) { d.normal_friction = -0.5; }, "snake.normal_friction");
  expect_field([](SnakeDefinition& d) { d.tangential_friction = std::nan(""); }, "snake.tangential_friction");
  expect_field([](SnakeDefinition& d) { d.gravity = -9.81; }, "snake.gravity");
  expect_field([](SnakeDefinition& d) { d.control_step = 0.0; }, "snake.control_step");
  expect_field([](SnakeDefinition& d) { d.substeps = 0; }, "snake.substeps");
  expect_field([](SnakeDefinition& d) { d.velocity_iterations = 0; }, "snake.velocity_iterations");
  expect_field([](SnakeDefinition& d) { d.position_iterations = -3; }, "snake.position_iterations");
  expect_field([](SnakeDefinition& d) { d.initial_heading = INFINITY; }, "snake.initial_heading");
}

TEST(WheelFriction, CancelsSmallSidewaysVelocityAndClampsLargeOne) {
  const WheelFriction ground{1.0, 0.1, 10.0};
  const double m = 0.5, dt = 0.005;  // Coulomb limits: mu_n m g dt = 0.025 N s, mu_t m g dt = 0.0025 N s
  // Segment along +x: y is sideways. 0.02 m/s sideways needs 0.01 N s, under the limit: stopped exactly.
  Vec2 j = wheel_friction_impulse(ground, m, {0.0, 0.02}, 0.0, dt);
  EXPECT_NEAR(j.x, 0.0, 1e-15);
  EXPECT_NEAR(j.y, -0.01, 1e-15);
  // 1 m/s sideways would need 0.5 N s: the wheels skid, the impulse is the limit.
  j = wheel_friction_impulse(ground, m, {0.0, 1.0}, 0.0, dt);
  EXPECT_NEAR(j.y, -0.025, 1e-15);
  // 1 m/s along the segment: only rolling resistance.
  j = wheel_friction_impulse(ground, m, {1.0, 0.0}, 0.0, dt);
  EXPECT_NEAR(j.x, -0.0025, 1e-15);
  EXPECT_NEAR(j.y, 0.0, 1e-15);
  // Turned by 90 degrees, x is now sideways.
  j = wheel_friction_impulse(ground, m, {1.0, 0.0}, std::numbers::pi / 2.0, dt);
  EXPECT_NEAR(j.x, -0.025, 1e-15);
  EXPECT_NEAR(j.y, 0.0, 1e-15);
  // At rest, nothing.
  j = wheel_friction_impulse(ground, m, {0.0, 0.0}, 0.3, dt);
  EXPECT_EQ(j.x, 0.0);
  EXPECT_EQ(j.y, 0.0);
}

TEST(SnakeSimulation, StartsStraightAtItsInitialPose) {
  SnakeDefinition d;
  d.initial_x = 1.5;
  d.initial_y = -2.0;
  d.initial_heading = 0.7;
  SnakeSimulation sim(d);
  EXPECT_EQ(sim.segment_count(), 9);
  EXPECT_EQ(sim.joint_count(), 8);
  EXPECT_NEAR(sim.centre_of_mass().x, 1.5, 1e-5);
  EXPECT_NEAR(sim.centre_of_mass().y, -2.0, 1e-5);
  EXPECT_NEAR(sim.head_heading(), 0.7, 1e-6);
  // The head is in front: 4 segment lengths from the centre along the heading.
  const Vec2 head = sim.head_position();
  EXPECT_NEAR(head.x, 1.5 + 4 * 0.18 * std::cos(0.7), 1e-5);
  EXPECT_NEAR(head.y, -2.0 + 4 * 0.18 * std::sin(0.7), 1e-5);
  for (double a : sim.joint_angles()) EXPECT_NEAR(a, 0.0, 1e-6);
  // Targets 0 at rest: nothing moves.
  for (int i = 0; i < 20; ++i) sim.step();
  EXPECT_NEAR(distance_from(sim.centre_of_mass(), {1.5, -2.0}), 0.0, 1e-5);
  EXPECT_DOUBLE_EQ(sim.time(), 1.0);
  EXPECT_EQ(sim.substep_count(), 200);
}

TEST(SnakeSimulation, ServosTrackClampedTargetsAndPositiveAnglesBendLeft) {
  SnakeSimulation sim{SnakeDefinition{}};
  const std::vector<double> bend(8, 0.3);
  for (int i = 0; i < 20; ++i) sim.step(bend);
  const std::vector<double> angles = sim.joint_angles();
  const std::vector<SegmentPose> poses = sim.segment_poses();
  for (std::size_t j = 0; j < 8; ++j) {
    EXPECT_NEAR(angles[j], 0.3, 0.01) << "joint " << j;
    // Joint angle = head-side segment angle - tail-side segment angle.
    EXPECT_NEAR(angles[j], poses[j].angle - poses[j + 1].angle, 1e-5);
  }
  // Every joint bent +0.3: going towards the head the body turns counter-clockwise (left).
  EXPECT_GT(poses[0].angle, poses[8].angle + 2.0);
  // Past the limit: the set-point is clamped, the joint stops at the limit.
  const std::vector<double> too_far(8, 1.5);
  sim.set_joint_targets(too_far);
  for (double t : sim.joint_targets()) EXPECT_DOUBLE_EQ(t, 60.0 * kDeg);
  for (int i = 0; i < 20; ++i) sim.step();
  for (double a : sim.joint_angles()) EXPECT_LT(a, 60.0 * kDeg + 0.02);
  for (double a : sim.joint_angles()) EXPECT_GT(a, 60.0 * kDeg - 0.05);
}

TEST(SnakeSimulation, RejectsBadTargets) {
  SnakeSimulation sim{SnakeDefinition{}};
  EXPECT_THROW(sim.set_joint_targets(std::vector<double>(7, 0.0)), std::invalid_argument);
  std::vector<double> targets(8, 0.0);
  targets[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(sim.set_joint_targets(targets), std::invalid_argument);
}

// The physics that makes the experiment possible: a head-to-tail wave propels the snake head first with
// the wheels' anisotropic friction, and barely at all when the friction is isotropic (mu_n = mu_t).
TEST(SnakeSimulation, AnisotropicFrictionPropelsHeadFirstIsotropicDoesNot) {
  SnakeDefinition wheels;
  SnakeDefinition isotropic;
  isotropic.normal_friction = isotropic.tangential_friction;
  SnakeSimulation a(wheels), b(isotropic);
  drive_wave(a, 120, 30.0 * kDeg, 0.0);
  drive_wave(b, 120, 30.0 * kDeg, 0.0);
  const double da = distance_from(a.centre_of_mass(), {0.0, 0.0});
  const double db = distance_from(b.centre_of_mass(), {0.0, 0.0});
  RecordProperty("anisotropic_d", std::to_string(da));
  RecordProperty("isotropic_d", std::to_string(db));
  EXPECT_GT(da, 4.0);
  EXPECT_GT(a.centre_of_mass().x, 4.0);  // forward: the initial heading is +x
  EXPECT_LT(db, 1.5);
  EXPECT_GT(da, 3.0 * db);
}

TEST(SnakeSimulation, HeadingIsUnwrappedThroughFullCircles) {
  SnakeSimulation sim{SnakeDefinition{}};
  double previous = sim.head_heading();
  double largest_jump = 0.0;
  // Offsets of +15 degrees on every joint: the snake circles left.
  drive_wave(sim, 120, 30.0 * kDeg, 15.0 * kDeg, [&](const SnakeSimulation& s) {
    largest_jump = std::max(largest_jump, std::abs(s.head_heading() - previous));
    previous = s.head_heading();
  });
  EXPECT_GT(sim.head_heading(), 1.5 * std::numbers::pi);  // past +180 degrees, not wrapped back
  EXPECT_LT(largest_jump, 0.5);                           // no 2 pi jumps between control steps
}

TEST(SnakeSimulation, StateAfterManyStepsIsAPureFunctionOfTheInputs) {
  const auto run = [](bool observe) {
    SnakeSimulation sim{SnakeDefinition{}};
    drive_wave(sim, 200, 35.0 * kDeg, 5.0 * kDeg, [observe](const SnakeSimulation& s) {
      if (observe) {  // observers must not perturb the state
        (void)s.segment_poses();
        (void)s.joint_angles();
        (void)s.centre_of_mass();
        (void)s.state_hash();
      }
    });
    return sim.state_hash();
  };
  const std::uint64_t first = run(false);
  EXPECT_EQ(run(false), first);
  EXPECT_EQ(run(true), first);
  // The hash does see the state: a different gait gives a different one.
  SnakeSimulation other{SnakeDefinition{}};
  drive_wave(other, 200, 35.0 * kDeg, -5.0 * kDeg);
  EXPECT_NE(other.state_hash(), first);
  // And moving a simulation keeps its state.
  SnakeSimulation moved{SnakeDefinition{}};
  drive_wave(moved, 100, 35.0 * kDeg, 5.0 * kDeg);
  SnakeSimulation target = std::move(moved);
  drive_wave(target, 100, 35.0 * kDeg, 5.0 * kDeg);
  EXPECT_EQ(target.state_hash(), first);
}

TEST(SnakeSimulation, ConcurrentSimulationsAreIndependent) {
  const auto run = [] {
    SnakeSimulation sim{SnakeDefinition{}};
    drive_wave(sim, 120, 30.0 * kDeg, 10.0 * kDeg);
    return sim.state_hash();
  };
  const std::uint64_t serial = run();
  std::uint64_t h1 = 0, h2 = 0;
  std::thread t1([&] { h1 = run(); });
  std::thread t2([&] { h2 = run(); });
  t1.join();
  t2.join();
  EXPECT_EQ(h1, serial);
  EXPECT_EQ(h2, serial);
}

}  // namespace
}  // namespace compctl
