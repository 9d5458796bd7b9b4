#include <compctl/core/error.hpp>
#include <compctl/tasks/registry.hpp>
#include <compctl/tasks/test_functions.hpp>

#include <gtest/gtest.h>

namespace compctl {
namespace {

TEST(TestFunctions, KnownValues) {
  const Eigen::Vector2d zero(0, 0), ones(1, 1), x(1, 2);
  EXPECT_EQ(TestFunction::value(TestFunctionKind::sphere, x), 5.0);
  EXPECT_EQ(TestFunction::value(TestFunctionKind::ellipsoid, x), 1.0 + 4e6);
  EXPECT_EQ(TestFunction::value(TestFunctionKind::rosenbrock, ones), 0.0);
  EXPECT_EQ(TestFunction::value(TestFunctionKind::rosenbrock, zero), 1.0);
  EXPECT_EQ(TestFunction::value(TestFunctionKind::rastrigin, zero), 0.0);
  EXPECT_NEAR(TestFunction::value(TestFunctionKind::rastrigin, Eigen::Vector2d(0.5, 0)), 0.25 + 20.0, 1e-12);
  EXPECT_EQ(TestFunction::value(TestFunctionKind::ackley, zero), 0.0);
  // Ackley at (1, 1): -20 e^{-0.2} - e^{1} + 20 + e = 20 - 20 e^{-0.2}
  EXPECT_NEAR(TestFunction::value(TestFunctionKind::ackley, ones), 20.0 - 20.0 * std::exp(-0.2), 1e-12);
}

TEST(TestFunctions, RegistryBuildsFromDescription) {
  auto task = make_task("rastrigin", {{"dimension", 5}, {"lower", -5.12}, {"upper", 5.12}});
  EXPECT_EQ(task->dimension(), 5);
  EXPECT_TRUE(task->search_space().bounded());
  auto again = task_from_description(task->describe());
  EXPECT_EQ(again->describe(), task->describe());
  EXPECT_FALSE(make_task("sphere", {})->search_space().has_bounds());
}

TEST(TestFunctions, BadSettingsNameTheField) {
  try {
    make_task("sphere", {{"dimension", 0}});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "sphere.dimension");
  }
  EXPECT_THROW(make_task("sphere", {{"dim", 3}}), ConfigError);
  EXPECT_THROW(make_task("sphere", {{"init_lower", 3}, {"init_upper", 2}}), ConfigError);
  EXPECT_THROW(make_task("sphere", {{"lower", -1}}), ConfigError);  // the initial region leaves the bounds
  EXPECT_THROW(make_task("levy", {}), ConfigError);
}

}  // namespace
}  // namespace compctl
